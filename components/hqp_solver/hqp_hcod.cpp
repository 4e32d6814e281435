// hqp_hcod: the HQP solver component on the hierarchical complete orthogonal decomposition
// (Escande, Mansard, Wieber, IJRR 2014). Same ports as hqp_cascade: the two swap at runtime.
#include "foothold/hqp/hcod.hpp"
#include "hqp_solver_component.hpp"

FOOTHOLD_PLUGIN(foothold::components::HqpSolverComponent<foothold::hqp::HcodSolver>, "hqp_hcod",
                "hierarchical QP, HCOD active set: hqp_problem -> hqp_solution, joint_command")
