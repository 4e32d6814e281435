// What a sample received from another process must satisfy before any component sees it:
// every floating-point value finite, enumerations within their IDL range, quaternions and
// normals of unit length, sequence sizes that agree with each other (the three joint
// sequences of a RobotState, the rows and columns of an HqpProblem). A sample that fails is
// dropped where DDS hands it over (Channel::receive) and counted on the reader's status;
// range checks that need the robot (the number of joints) stay with the component.
#pragma once

#include "foothold/messages.hpp"

namespace foothold::runtime {

/// nullptr when `sample` is acceptable, else a static text naming the first offending field
/// (no allocation: called on the tick thread).
const char* check_sample(const msg::RobotState& sample);
const char* check_sample(const msg::JointCommand& sample);
const char* check_sample(const msg::ContactSet& sample);
const char* check_sample(const msg::WalkingCommand& sample);
const char* check_sample(const msg::WalkingReference& sample);
const char* check_sample(const msg::WalkingStatus& sample);
const char* check_sample(const msg::HqpProblem& sample);
const char* check_sample(const msg::HqpSolution& sample);
const char* check_sample(const msg::ComponentStatus& sample);
const char* check_sample(const msg::ExecutorRequest& sample);
const char* check_sample(const msg::ExecutorReply& sample);

}  // namespace foothold::runtime
