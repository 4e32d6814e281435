// The topic types of foothold (generated from idl/*.idl by fastddsgen) and their traits.
#pragma once

#include <foothold_msgs/common.h>
#include <foothold_msgs/commonPubSubTypes.h>
#include <foothold_msgs/contact.h>
#include <foothold_msgs/contactPubSubTypes.h>
#include <foothold_msgs/executor.h>
#include <foothold_msgs/executorPubSubTypes.h>
#include <foothold_msgs/hqp.h>
#include <foothold_msgs/hqpPubSubTypes.h>
#include <foothold_msgs/robot.h>
#include <foothold_msgs/robotPubSubTypes.h>
#include <foothold_msgs/walking.h>
#include <foothold_msgs/walkingPubSubTypes.h>

namespace foothold {

/// MessageTraits<T>::type_name is the DDS type name of topic type T ("foothold::msg::X");
/// MessageTraits<T>::PubSubType is its Fast DDS type support.
template <class T>
struct MessageTraits;

#define FOOTHOLD_MESSAGE(Type)                                      \
  template <>                                                       \
  struct MessageTraits<msg::Type> {                                 \
    using PubSubType = msg::Type##PubSubType;                       \
    static constexpr const char* type_name = "foothold::msg::" #Type; \
  };

FOOTHOLD_MESSAGE(RobotState)
FOOTHOLD_MESSAGE(JointCommand)
FOOTHOLD_MESSAGE(ContactSet)
FOOTHOLD_MESSAGE(WalkingCommand)
FOOTHOLD_MESSAGE(WalkingReference)
FOOTHOLD_MESSAGE(WalkingStatus)
FOOTHOLD_MESSAGE(HqpProblem)
FOOTHOLD_MESSAGE(HqpSolution)
FOOTHOLD_MESSAGE(ComponentStatus)
FOOTHOLD_MESSAGE(ExecutorRequest)
FOOTHOLD_MESSAGE(ExecutorReply)
#undef FOOTHOLD_MESSAGE

}  // namespace foothold
