// One DomainParticipant per process, shared by its components and tools, with foothold's
// transport and QoS conventions (docs/design.md).
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>

#include "foothold/component.hpp"
#include "foothold/runtime/channel.hpp"

namespace eprosima::fastdds::dds {
class DomainParticipant;
class Publisher;
class Subscriber;
class Topic;
class DataWriterListener;
class DataReaderListener;
}  // namespace eprosima::fastdds::dds
namespace eprosima::fastrtps::rtps {
struct GUID_t;
}  // namespace eprosima::fastrtps::rtps

namespace foothold::runtime {

struct SecurityIdentity;

enum class Transport {
  localhost,   ///< UDP on 127.0.0.1 + shared memory; nothing leaves the machine (default)
  shm,         ///< shared memory only (no UDP at all)
  lan          ///< Fast DDS defaults: UDP multicast discovery on every interface + SHM
};
Transport parse_transport(const std::string& text);  // throws std::invalid_argument

/// A DDS GUID as 16 bytes (prefix, then entity id).
Guid guid_of(const eprosima::fastrtps::rtps::GUID_t& guid);

/// QoS families used by foothold.
enum class QosKind {
  control,     ///< data-flow topics between components
  status,      ///< ComponentStatus: RELIABLE, KEEP_LAST per writer
  service      ///< executor requests and replies
};

struct QosSettings {
  QosKind kind = QosKind::control;
  RunMode mode = RunMode::realtime;
  double writer_period = 0.0;       ///< s; sets deadline QoS in realtime (0: none)
  double lockstep_timeout = 10.0;   ///< s; writer blocking time in lockstep
  /// A reader of a topic written outside the deployment (a tool, another vendor's DDS):
  /// no deadline and no liveliness lease are requested, since a foreign writer offers the
  /// DDS defaults (infinite) and a stricter request would not match it.
  bool foreign_writer = false;
};

/// Called from DDS threads when a remote writer of a topic is lost (liveliness) or late
/// (deadline). Must be thread-safe.
using PeerEventHandler = std::function<void(const std::string& topic, const std::string& what)>;

class DdsNode {
 public:
  /// Creates the participant. `name` shows in discovery (e.g. "foothold/sim"). With
  /// `statistics`, Fast DDS publishes its statistics topics (latency, throughput, resent
  /// data, discovery, ...) for eProsima's Fast DDS Monitor; the FASTDDS_STATISTICS
  /// environment variable works as well.
  /// With `security`, the participant authenticates, is access-controlled and encrypts with
  /// that identity's files (security.hpp); it then meets only participants of the same CA.
  DdsNode(int domain, Transport transport, const std::string& name, bool statistics = false,
          const SecurityIdentity* security = nullptr);
  ~DdsNode();
  DdsNode(const DdsNode&) = delete;
  DdsNode& operator=(const DdsNode&) = delete;

  eprosima::fastdds::dds::DomainParticipant& participant() { return *participant_; }

  /// The topic `name` of foothold type `type_name` (registered on first use). Throws if the
  /// topic exists with another type or the type is unknown.
  eprosima::fastdds::dds::Topic& topic(const std::string& name, const std::string& type_name);

  /// Creates the writer of `channel` (kept in channel.dds_writer, matched readers counted in
  /// channel.matched_readers).
  void create_writer(Channel& channel, const QosSettings& qos);
  /// Creates the reader of `channel`; `on_data` is called (from a DDS thread) when samples
  /// arrive, `on_peer_event` when the writer is lost or late.
  void create_reader(Channel& channel, const QosSettings& qos, std::function<void()> on_data,
                     PeerEventHandler on_peer_event);

  /// Plain typed endpoints for tools (CLI, status, requests): raw Fast DDS objects.
  eprosima::fastdds::dds::DataWriter* create_plain_writer(const std::string& topic,
                                                          const std::string& type_name,
                                                          const QosSettings& qos);
  eprosima::fastdds::dds::DataReader* create_plain_reader(
      const std::string& topic, const std::string& type_name, const QosSettings& qos,
      eprosima::fastdds::dds::DataReaderListener* listener);

 private:
  eprosima::fastdds::dds::DomainParticipant* participant_ = nullptr;
  eprosima::fastdds::dds::Publisher* publisher_ = nullptr;
  eprosima::fastdds::dds::Subscriber* subscriber_ = nullptr;
  std::map<std::string, eprosima::fastdds::dds::Topic*> topics_;
  std::vector<std::unique_ptr<eprosima::fastdds::dds::DataWriterListener>> writer_listeners_;
  std::vector<std::unique_ptr<eprosima::fastdds::dds::DataReaderListener>> reader_listeners_;
  std::mutex mutex_;
};

/// Reserved topics of the executors.
inline constexpr const char* kStatusTopic = "foothold/status";
inline constexpr const char* kRequestTopic = "foothold/request";
inline constexpr const char* kReplyTopic = "foothold/reply";

}  // namespace foothold::runtime
