// hqp_cascade: the HQP solver component on the cascade of dense QPs (one per level).
#include "foothold/hqp/cascade.hpp"
#include "hqp_solver_component.hpp"

FOOTHOLD_PLUGIN(foothold::components::HqpSolverComponent<foothold::hqp::CascadeHqpSolver>,
                "hqp_cascade",
                "hierarchical QP, cascade of dense QPs: hqp_problem -> hqp_solution, joint_command")
