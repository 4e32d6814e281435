// URDF: parsed with the browser's DOMParser into a plain description, then built into a three.js
// kinematic tree (link groups, joint origin groups, joint motion groups).
import {
  BoxGeometry,
  CylinderGeometry,
  EdgesGeometry,
  Euler,
  Group,
  LineSegments,
  Mesh,
  Quaternion,
  SphereGeometry,
  Vector3,
} from "three";

const numbers = (text, count, fallback) => {
  if (text == null || text.trim() === "") return fallback.slice();
  const v = text.trim().split(/\s+/).map(Number);
  if (v.length !== count || !v.every(Number.isFinite)) throw new Error(`URDF: "${text}" is not ${count} numbers`);
  return v;
};
const childrenNamed = (el, name) => Array.from(el.children).filter((c) => c.tagName === name);
const firstChild = (el, name) => childrenNamed(el, name)[0];

function parseOrigin(el) {
  const o = el && firstChild(el, "origin");
  return {
    xyz: numbers(o?.getAttribute("xyz"), 3, [0, 0, 0]),
    rpy: numbers(o?.getAttribute("rpy"), 3, [0, 0, 0]),
  };
}

function parseGeometry(el) {
  const g = firstChild(el, "geometry");
  const shape = g && Array.from(g.children)[0];
  if (!shape) return null;
  switch (shape.tagName) {
    case "box":
      return { type: "box", size: numbers(shape.getAttribute("size"), 3, [0, 0, 0]) };
    case "cylinder":
      return { type: "cylinder", radius: Number(shape.getAttribute("radius")), length: Number(shape.getAttribute("length")) };
    case "sphere":
      return { type: "sphere", radius: Number(shape.getAttribute("radius")) };
    case "mesh":
      return {
        type: "mesh",
        filename: shape.getAttribute("filename") ?? "",
        scale: numbers(shape.getAttribute("scale"), 3, [1, 1, 1]),
      };
    default:
      return { type: shape.tagName };
  }
}

/** Parses URDF text into { name, links: Map, joints: [], root }. Throws a readable Error. */
export function parseUrdf(text) {
  const doc = new DOMParser().parseFromString(text, "application/xml");
  const error = doc.getElementsByTagName("parsererror")[0];
  if (error) throw new Error(`URDF is not valid XML: ${error.textContent.trim().split("\n")[0]}`);
  const robot = doc.documentElement;
  if (robot.tagName !== "robot") throw new Error(`URDF root element is <${robot.tagName}>, expected <robot>`);
  const links = new Map();
  for (const l of childrenNamed(robot, "link")) {
    const name = l.getAttribute("name");
    const part = (tag) =>
      childrenNamed(l, tag)
        .map((v) => ({ origin: parseOrigin(v), geometry: parseGeometry(v) }))
        .filter((v) => v.geometry);
    const inertial = firstChild(l, "inertial");
    links.set(name, {
      name,
      visuals: part("visual"),
      collisions: part("collision"),
      inertial: inertial
        ? { origin: parseOrigin(inertial), mass: Number(firstChild(inertial, "mass")?.getAttribute("value") ?? 0) }
        : null,
    });
  }
  const joints = childrenNamed(robot, "joint").map((j) => {
    const axis = firstChild(j, "axis");
    const a = numbers(axis?.getAttribute("xyz"), 3, [1, 0, 0]);
    const n = Math.hypot(...a) || 1;
    return {
      name: j.getAttribute("name"),
      type: j.getAttribute("type"),
      parent: firstChild(j, "parent")?.getAttribute("link"),
      child: firstChild(j, "child")?.getAttribute("link"),
      origin: parseOrigin(j),
      axis: a.map((x) => x / n),
    };
  });
  for (const j of joints) {
    if (!links.has(j.parent) || !links.has(j.child))
      throw new Error(`URDF joint "${j.name}" links "${j.parent}" to "${j.child}": unknown link`);
  }
  const children = new Set(joints.map((j) => j.child));
  const roots = [...links.keys()].filter((l) => !children.has(l));
  if (roots.length !== 1) throw new Error(`URDF has ${roots.length} root links (${roots.slice(0, 4).join(", ")}), expected one`);
  return { name: robot.getAttribute("name") ?? "", links, joints, root: roots[0] };
}

/** Actuated joints in robot_model's order: depth-first pre-order, siblings by joint name. */
export function defaultJointOrder(model) {
  const order = [];
  const visit = (link) => {
    const js = model.joints.filter((j) => j.parent === link).sort((a, b) => (a.name < b.name ? -1 : a.name > b.name ? 1 : 0));
    for (const j of js) {
      if (j.type !== "fixed") order.push(j.name);
      visit(j.child);
    }
  };
  visit(model.root);
  return order;
}

const applyOrigin = (object, origin) => {
  object.position.set(...origin.xyz);
  // URDF rpy: fixed-axis roll, pitch, yaw = Rz(yaw) Ry(pitch) Rx(roll): three's "ZYX" order.
  object.quaternion.setFromEuler(new Euler(origin.rpy[0], origin.rpy[1], origin.rpy[2], "ZYX"));
};

/**
 * Builds the robot: `meshGeometry(filename)` returns a BufferGeometry for a mesh file (or null:
 * skipped). Returns { root, links: Map name -> Object3D, setJoints(values: Float64Array-like),
 * jointOrder }.
 */
export function buildRobot(model, { material, edgeMaterial, meshGeometry, jointOrder }) {
  const links = new Map();
  const edgesByGeometry = new Map();
  for (const [name, link] of model.links) {
    const group = new Group();
    group.name = name;
    for (const visual of link.visuals) {
      const g = visual.geometry;
      let geometry = null;
      let correction = null;
      if (g.type === "box") geometry = new BoxGeometry(...g.size);
      else if (g.type === "cylinder") {
        geometry = new CylinderGeometry(g.radius, g.radius, g.length, 24);
        correction = new Quaternion().setFromAxisAngle(new Vector3(1, 0, 0), Math.PI / 2); // three: y axis, URDF: z
      } else if (g.type === "sphere") geometry = new SphereGeometry(g.radius, 24, 16);
      else if (g.type === "mesh") geometry = meshGeometry(g.filename);
      if (!geometry) continue;
      const holder = new Group();
      applyOrigin(holder, visual.origin);
      const mesh = new Mesh(geometry, material);
      if (correction) mesh.quaternion.copy(correction);
      if (g.type === "mesh") mesh.scale.set(...g.scale);
      mesh.userData.robotLink = name;
      holder.add(mesh);
      if (edgeMaterial) {
        let edges = edgesByGeometry.get(geometry);
        if (!edges) {
          edges = new EdgesGeometry(geometry, 25);
          edgesByGeometry.set(geometry, edges);
        }
        const lines = new LineSegments(edges, edgeMaterial);
        lines.quaternion.copy(mesh.quaternion);
        lines.scale.copy(mesh.scale);
        holder.add(lines);
      }
      group.add(holder);
    }
    links.set(name, group);
  }
  const motions = new Map();
  for (const j of model.joints) {
    const origin = new Group();
    origin.name = `${j.name}/origin`;
    applyOrigin(origin, j.origin);
    const motion = new Group();
    motion.name = j.name;
    origin.add(motion);
    motion.add(links.get(j.child));
    links.get(j.parent).add(origin);
    motions.set(j.name, { joint: j, motion, axis: new Vector3(...j.axis) });
  }
  const order = (jointOrder ?? defaultJointOrder(model)).map((name) => motions.get(name) ?? null);
  const root = links.get(model.root);
  return {
    root,
    links,
    jointOrder: order,
    /** values[k] is the position of jointOrder[k] (rad or m). */
    setJoints(values) {
      const n = Math.min(values.length, order.length);
      for (let k = 0; k < n; k++) {
        const m = order[k];
        if (!m) continue;
        const v = values[k];
        if (m.joint.type === "revolute" || m.joint.type === "continuous") m.motion.quaternion.setFromAxisAngle(m.axis, v);
        else if (m.joint.type === "prismatic") m.motion.position.copy(m.axis).multiplyScalar(v);
      }
    },
  };
}
