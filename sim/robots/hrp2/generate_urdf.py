#!/usr/bin/env python3
"""Writes hrp2.urdf (next to this script) from the tables below, and prints the total mass and
the centre-of-mass height in the half-sitting posture with the soles on z = 0.

Every number is documented in README.md. Each link is modelled as a solid box (inertia about
its centre of mass from the box formula, so it is positive definite and satisfies the triangle
inequality by construction); visuals are the same boxes. Frames: x forward, y left, z up; all
joint frames are parallel to the waist frame at q = 0.
"""
import math
import os

HALF_SITTING = {}  # filled from half_sitting.txt

# name, parent link, joint, axis, origin in the parent frame (m), mass (kg), com (m), box (m),
# limits: lower, upper (deg), velocity (rad/s), effort (N m)
def leg(side):
    s = 1.0 if side == "L" else -1.0
    p = side + "LEG"
    sole_y = 0.0125 * -s  # sole centre: y in {-0.045, 0.07} (right), mirrored for the left foot
    # Hip roll limits mirror between sides (outward abduction is positive roll for the left leg).
    roll = (-20.0, 35.0) if side == "L" else (-35.0, 20.0)
    yaw = (-30.0, 45.0) if side == "L" else (-45.0, 30.0)
    ankle_roll = (-35.0, 20.0) if side == "L" else (-20.0, 35.0)
    return [
        (p + "_LINK0", "BODY", p + "_JOINT0", "z", (0, 0.06 * s, 0), 0.8, (0, 0, -0.05), (0.08, 0.08, 0.10), yaw, 3.5, 120),
        (p + "_LINK1", p + "_LINK0", p + "_JOINT1", "x", (0, 0.035 * s, -0.10), 0.8, (0, 0, 0), (0.10, 0.08, 0.08), roll, 3.5, 200),
        (p + "_LINK2", p + "_LINK1", p + "_JOINT2", "y", (0, 0, 0), 3.2, (0, 0, -0.15), (0.10, 0.10, 0.30), (-125.0, 42.0), 4.0, 250),
        (p + "_LINK3", p + "_LINK2", p + "_JOINT3", "y", (0, 0, -0.30), 2.0, (0, 0, -0.14), (0.09, 0.09, 0.30), (-2.0, 150.0), 4.0, 300),
        (p + "_LINK4", p + "_LINK3", p + "_JOINT4", "y", (0, 0, -0.30), 0.5, (0, 0, 0), (0.06, 0.06, 0.06), (-75.0, 42.0), 4.0, 200),
        (p + "_LINK5", p + "_LINK4", p + "_JOINT5", "x", (0, 0, 0), 1.2, (0.015, sole_y, -0.08), (0.19, 0.115, 0.05), ankle_roll, 4.0, 150),
    ]

def arm(side):
    s = 1.0 if side == "L" else -1.0
    p = side + "ARM"
    roll = (-10.0, 95.0) if side == "L" else (-95.0, 10.0)
    yaw = (-92.0, 92.0)
    return [
        (p + "_LINK0", "CHEST_LINK1", p + "_JOINT0", "y", (0, 0.25 * s, 0.25), 0.7, (0, 0, 0), (0.08, 0.08, 0.08), (-180.0, 60.0), 3.5, 80),
        (p + "_LINK1", p + "_LINK0", p + "_JOINT1", "x", (0, 0, 0), 0.7, (0, 0, -0.03), (0.08, 0.08, 0.08), roll, 3.5, 80),
        (p + "_LINK2", p + "_LINK1", p + "_JOINT2", "z", (0, 0, 0), 1.5, (0, 0, -0.12), (0.08, 0.08, 0.25), yaw, 4.0, 60),
        (p + "_LINK3", p + "_LINK2", p + "_JOINT3", "y", (0, 0, -0.25), 1.0, (0, 0, -0.10), (0.07, 0.07, 0.22), (-130.0, 4.0), 4.0, 60),
        (p + "_LINK4", p + "_LINK3", p + "_JOINT4", "z", (0, 0, -0.25), 0.4, (0, 0, 0), (0.06, 0.06, 0.06), yaw, 5.0, 20),
        (p + "_LINK5", p + "_LINK4", p + "_JOINT5", "y", (0, 0, 0), 0.5, (0, 0, -0.05), (0.06, 0.08, 0.10), (-90.0, 90.0), 5.0, 20),
        (p + "_LINK6", p + "_LINK5", p + "_JOINT6", "y", (0, 0, -0.10), 0.25, (0, 0, -0.05), (0.04, 0.04, 0.10), (-16.0, 60.0), 5.0, 10),
    ]

BODY = ("BODY", 10.0, (0, 0, 0.04), (0.20, 0.25, 0.15))
LINKS = [
    ("CHEST_LINK0", "BODY", "CHEST_JOINT0", "z", (0, 0, 0.15), 1.0, (0, 0, 0), (0.10, 0.10, 0.05), (-45.0, 45.0), 4.0, 200),
    ("CHEST_LINK1", "CHEST_LINK0", "CHEST_JOINT1", "y", (0, 0, 0), 18.0, (-0.02, 0, 0.19), (0.25, 0.30, 0.35), (-5.0, 60.0), 4.0, 200),
    ("HEAD_LINK0", "CHEST_LINK1", "HEAD_JOINT0", "z", (0, 0, 0.30), 0.4, (0, 0, 0), (0.05, 0.05, 0.05), (-45.0, 45.0), 5.0, 20),
    ("HEAD_LINK1", "HEAD_LINK0", "HEAD_JOINT1", "y", (0, 0, 0), 1.6, (0.02, 0, 0.15), (0.18, 0.16, 0.28), (-30.0, 45.0), 5.0, 20),
] + leg("R") + leg("L") + arm("R") + arm("L")

AXES = {"x": (1, 0, 0), "y": (0, 1, 0), "z": (0, 0, 1)}
# Collision shapes other than the soles: what can touch the terrain in a fall (the plant's fall
# monitor stops the run when one of them does). (link, shape, centre, size or radius)
FALL_COLLISIONS = [
    ("BODY", "box", (0, 0, 0.02), (0.20, 0.25, 0.15)),
    ("CHEST_LINK1", "box", (-0.02, 0, 0.19), (0.25, 0.30, 0.35)),
    ("HEAD_LINK1", "sphere", (0.02, 0, 0.15), 0.12),
] + [(s + "LEG_LINK3", "sphere", (0.045, 0, 0), 0.05) for s in "RL"] \
  + [(s + "ARM_LINK3", "sphere", (0, 0, 0), 0.045) for s in "RL"] \
  + [(s + "ARM_LINK6", "sphere", (0, 0, -0.06), 0.04) for s in "RL"]
SOLE = {"R": ((0.015, 0.0125, -0.095), (0.19, 0.115, 0.02)), "L": ((0.015, -0.0125, -0.095), (0.19, 0.115, 0.02))}


def box_inertia(m, size):
    a, b, c = size
    return (m * (b * b + c * c) / 12, m * (a * a + c * c) / 12, m * (a * a + b * b) / 12)


def f(v):
    return " ".join("%.6g" % x for x in v)


def link_xml(name, mass, com, size, extra=""):
    ixx, iyy, izz = box_inertia(mass, size)
    return (f'  <link name="{name}">\n'
            f'    <inertial><origin xyz="{f(com)}" rpy="0 0 0"/><mass value="{mass:g}"/>\n'
            f'      <inertia ixx="{ixx:.6g}" ixy="0" ixz="0" iyy="{iyy:.6g}" iyz="0" izz="{izz:.6g}"/></inertial>\n'
            f'    <visual><origin xyz="{f(com)}" rpy="0 0 0"/><geometry><box size="{f(size)}"/></geometry></visual>\n'
            f'{extra}  </link>\n')


def write(path):
    out = ['<?xml version="1.0"?>\n',
           '<!-- HRP-2-class humanoid written from published figures; GENERATED by generate_urdf.py\n'
           '     (edit the tables there, not this file). Sources of every number: README.md. -->\n',
           '<robot name="hrp2" xmlns:drake="http://drake.mit.edu">\n']
    body_extra = "".join(
        f'    <collision><origin xyz="{f(c)}" rpy="0 0 0"/><geometry><box size="{f(d)}"/></geometry></collision>\n'
        for (link, shape, c, d) in FALL_COLLISIONS if link == "BODY")
    out.append(link_xml(*BODY, extra=body_extra))
    for (name, parent, joint, axis, origin, mass, com, size, lim, vel, eff) in LINKS:
        extra = ""
        if name.endswith("LEG_LINK5"):
            c, s = SOLE[name[0]]
            extra = (f'    <collision name="{name[0]}_SOLE"><origin xyz="{f(c)}" rpy="0 0 0"/>'
                     f'<geometry><box size="{f(s)}"/></geometry></collision>\n')
        for (link, shape, centre, dims) in FALL_COLLISIONS:
            if link == name:
                geometry = (f'<box size="{f(dims)}"/>' if shape == "box" else f'<sphere radius="{dims:g}"/>')
                extra += (f'    <collision><origin xyz="{f(centre)}" rpy="0 0 0"/>'
                          f'<geometry>{geometry}</geometry></collision>\n')
        out.append(link_xml(name, mass, com, size, extra))
        out.append(f'  <joint name="{joint}" type="revolute">\n'
                   f'    <parent link="{parent}"/><child link="{name}"/>\n'
                   f'    <origin xyz="{f(origin)}" rpy="0 0 0"/><axis xyz="{f(AXES[axis])}"/>\n'
                   f'    <limit lower="{math.radians(lim[0]):.6f}" upper="{math.radians(lim[1]):.6f}" '
                   f'velocity="{vel:g}" effort="{eff:g}"/>\n'
                   f'    <dynamics damping="{drive(joint)[1]:g}"/>\n'
                   f'  </joint>\n')
    # Each joint's drive (README.md, "Actuators"): viscous damping and the reflected rotor
    # inertia, in Drake's transmission convention (gear ratio 1: the value is already reflected).
    for (name, parent, joint, *_rest) in LINKS:
        rotor, _damping = drive(joint)
        out.append(f'  <transmission name="{joint}_drive">\n'
                   f'    <type>transmission_interface/SimpleTransmission</type>\n'
                   f'    <joint name="{joint}"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface></joint>\n'
                   f'    <actuator name="{joint}_motor"><drake:rotor_inertia value="{rotor:g}"/>'
                   f'<drake:gear_ratio value="1"/></actuator>\n'
                   f'  </transmission>\n')
    out.append('</robot>\n')
    with open(path, "w") as fh:
        fh.write("".join(out))


def drive(joint):
    """(reflected rotor inertia kg m^2, viscous damping N m s/rad) of a joint: the order of a
    1e-5 kg m^2 rotor behind a 100:1-200:1 harmonic drive on the legs and chest, less towards
    the hands; ankles damped more (README.md, "Actuators")."""
    part, index = joint.split("_JOINT")
    index = int(index)
    if part == "CHEST":
        return 0.3, 2.0
    if part == "HEAD":
        return 0.05, 0.5
    if part.endswith("ARM"):
        return (0.2 if index <= 1 else 0.1 if index <= 3 else 0.01), 0.5
    return 0.3, (5.0 if index >= 4 else 2.0)   # legs


def rot(axis, a):
    c, s = math.cos(a), math.sin(a)
    return {"x": [[1, 0, 0], [0, c, -s], [0, s, c]], "y": [[c, 0, s], [0, 1, 0], [-s, 0, c]],
            "z": [[c, -s, 0], [s, c, 0], [0, 0, 1]]}[axis]


def mul(A, B):
    return [[sum(A[i][k] * B[k][j] for k in range(3)) for j in range(3)] for i in range(3)]


def app(A, v):
    return [sum(A[i][k] * v[k] for k in range(3)) for i in range(3)]


def check(posture):
    frames = {"BODY": ([[1, 0, 0], [0, 1, 0], [0, 0, 1]], [0, 0, 0])}
    total, moment = BODY[1], [BODY[1] * x for x in BODY[2]]
    for (name, parent, joint, axis, origin, mass, com, size, *_rest) in LINKS:
        R, p = frames[parent]
        p2 = [p[i] + app(R, origin)[i] for i in range(3)]
        R2 = mul(R, rot(axis, posture.get(joint, 0.0)))
        frames[name] = (R2, p2)
        c = [p2[i] + app(R2, com)[i] for i in range(3)]
        total += mass
        moment = [moment[i] + mass * c[i] for i in range(3)]
    sole = frames["RLEG_LINK5"][1][2] - 0.105
    com = [m / total for m in moment]
    print("total mass %.2f kg, CoM above the soles %.4f m (x %.4f), waist height %.4f m"
          % (total, com[2] - sole, com[0], -sole))


if __name__ == "__main__":
    here = os.path.dirname(os.path.abspath(__file__))
    posture = {}
    with open(os.path.join(here, "half_sitting.txt")) as fh:
        for line in fh:
            line = line.split("#")[0].split()
            if line:
                posture[line[0]] = float(line[1])
    write(os.path.join(here, "hrp2.urdf"))
    check(posture)
