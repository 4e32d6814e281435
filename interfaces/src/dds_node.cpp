#include "foothold/runtime/dds_node.hpp"
#include "foothold/runtime/security.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>

namespace fdds = eprosima::fastdds::dds;

namespace foothold::runtime {

Transport parse_transport(const std::string& text) {
  if (text == "localhost") return Transport::localhost;
  if (text == "shm") return Transport::shm;
  if (text == "lan") return Transport::lan;
  throw std::invalid_argument("transport '" + text + "': expected localhost, shm or lan");
}

namespace {

eprosima::fastrtps::Duration_t to_duration(double seconds) {
  const auto whole = static_cast<std::int32_t>(std::floor(seconds));
  const auto nanos = static_cast<std::uint32_t>((seconds - whole) * 1e9);
  return eprosima::fastrtps::Duration_t(whole, nanos);
}

class CountingWriterListener final : public fdds::DataWriterListener {
 public:
  explicit CountingWriterListener(Channel& channel) : channel_(channel) {}
  void on_publication_matched(fdds::DataWriter*,
                              const fdds::PublicationMatchedStatus& info) override {
    channel_.matched_readers.store(info.current_count);
  }

 private:
  Channel& channel_;
};

class ChannelReaderListener final : public fdds::DataReaderListener {
 public:
  ChannelReaderListener(Channel& channel, std::function<void()> on_data,
                        PeerEventHandler on_peer_event)
      : channel_(channel), topic_(channel.topic()), on_data_(std::move(on_data)),
        on_peer_event_(std::move(on_peer_event)) {}

  void on_data_available(fdds::DataReader*) override {
    if (on_data_) on_data_();
  }
  void on_liveliness_changed(fdds::DataReader*,
                             const fdds::LivelinessChangedStatus& status) override {
    if (status.not_alive_count_change > 0 && on_peer_event_)
      on_peer_event_(topic_, "writer lost liveliness (its process stopped or hangs)");
  }
  void on_subscription_matched(fdds::DataReader*,
                               const fdds::SubscriptionMatchedStatus& status) override {
    if (status.current_count_change > 0) {   // who matched: the lockstep link is named by it
      channel_.note_matched_writer(
          guid_of(eprosima::fastrtps::rtps::iHandle2GUID(status.last_publication_handle)));
    }
    if (status.current_count_change < 0 && on_peer_event_)
      on_peer_event_(topic_, "writer left");
  }
  void on_requested_deadline_missed(fdds::DataReader*,
                                    const fdds::RequestedDeadlineMissedStatus& status) override {
    if (on_peer_event_ && status.total_count_change > 0)
      on_peer_event_(topic_, "deadline missed: no sample within the expected period");
    if (on_data_) on_data_();  // wake a waiting loop so that it can look at the peer state
  }

 private:
  Channel& channel_;
  std::string topic_;
  std::function<void()> on_data_;
  PeerEventHandler on_peer_event_;
};

void apply_common(const QosSettings& settings, fdds::ReliabilityQosPolicy& reliability,
                  fdds::HistoryQosPolicy& history, fdds::ResourceLimitsQosPolicy& limits,
                  fdds::LivelinessQosPolicy& liveliness, fdds::DeadlineQosPolicy& deadline) {
  reliability.kind = fdds::RELIABLE_RELIABILITY_QOS;
  // A writer that disappears is noticed within a second, not Fast DDS's default 20 s.
  liveliness.kind = fdds::AUTOMATIC_LIVELINESS_QOS;
  if (!settings.foreign_writer) {
    liveliness.lease_duration = to_duration(1.0);
    liveliness.announcement_period = to_duration(0.25);
  }
  switch (settings.kind) {
    case QosKind::control:
      if (settings.mode == RunMode::lockstep) {
        // Every sample matters in lockstep: keep them all, bounded, so a fast writer is
        // throttled by its slowest reader instead of overwriting samples.
        history.kind = fdds::KEEP_ALL_HISTORY_QOS;
        limits.max_samples = 64;
        limits.max_instances = 1;
        limits.max_samples_per_instance = 64;
        reliability.max_blocking_time = to_duration(settings.lockstep_timeout);
      } else {
        // The newest sample is what a realtime reader uses, but every sample is delivered:
        // a history of 32 periods on both sides rides out a stall of the reader's tick thread
        // (the 10-minute soak's worst is about 22 ms) without a sample being replaced unread.
        history.kind = fdds::KEEP_LAST_HISTORY_QOS;
        history.depth = 32;
        if (settings.writer_period > 0.0 && !settings.foreign_writer)
          deadline.period = to_duration(std::max(0.05, 20.0 * settings.writer_period));
      }
      break;
    case QosKind::status:
      history.kind = fdds::KEEP_LAST_HISTORY_QOS;
      history.depth = 64;
      break;
    case QosKind::service:
      history.kind = fdds::KEEP_LAST_HISTORY_QOS;
      history.depth = 16;
      break;
  }
}

}  // namespace

Guid guid_of(const eprosima::fastrtps::rtps::GUID_t& guid) {
  Guid bytes{};
  std::copy(guid.guidPrefix.value, guid.guidPrefix.value + 12, bytes.begin());
  std::copy(guid.entityId.value, guid.entityId.value + 4, bytes.begin() + 12);
  return bytes;
}

DdsNode::DdsNode(int domain, Transport transport, const std::string& name, bool statistics,
                 const SecurityIdentity* security) {
  fdds::DomainParticipantQos qos;
  qos.name(name);
  if (security) {
    // Fast DDS's builtin plugins (DDS Security 1.1): PKI-DH, Access-Permissions, AES-GCM-GMAC.
    auto& p = qos.properties().properties();
    p.emplace_back("dds.sec.auth.plugin", "builtin.PKI-DH");
    p.emplace_back("dds.sec.auth.builtin.PKI-DH.identity_ca", "file://" + security->ca_certificate);
    p.emplace_back("dds.sec.auth.builtin.PKI-DH.identity_certificate", "file://" + security->certificate);
    p.emplace_back("dds.sec.auth.builtin.PKI-DH.private_key", "file://" + security->private_key);
    p.emplace_back("dds.sec.access.plugin", "builtin.Access-Permissions");
    p.emplace_back("dds.sec.access.builtin.Access-Permissions.permissions_ca",
                   "file://" + security->ca_certificate);
    p.emplace_back("dds.sec.access.builtin.Access-Permissions.governance", "file://" + security->governance);
    p.emplace_back("dds.sec.access.builtin.Access-Permissions.permissions", "file://" + security->permissions);
    p.emplace_back("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
  }
  if (statistics) {
    qos.properties().properties().emplace_back(
        "fastdds.statistics",
        "HISTORY_LATENCY_TOPIC;NETWORK_LATENCY_TOPIC;PUBLICATION_THROUGHPUT_TOPIC;"
        "SUBSCRIPTION_THROUGHPUT_TOPIC;RTPS_SENT_TOPIC;RTPS_LOST_TOPIC;RESENT_DATAS_TOPIC;"
        "HEARTBEAT_COUNT_TOPIC;ACKNACK_COUNT_TOPIC;DATA_COUNT_TOPIC;DISCOVERY_TOPIC;"
        "PHYSICAL_DATA_TOPIC");
  }
  // A process that is killed is forgotten after 3 s instead of 20 s.
  qos.wire_protocol().builtin.discovery_config.leaseDuration = to_duration(3.0);
  qos.wire_protocol().builtin.discovery_config.leaseDuration_announcementperiod =
      to_duration(0.5);
  if (transport != Transport::lan) {
    qos.transport().use_builtin_transports = false;
    auto shm = std::make_shared<eprosima::fastdds::rtps::SharedMemTransportDescriptor>();
    qos.transport().user_transports.push_back(shm);
    if (transport == Transport::localhost) {
      auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
      udp->interfaceWhiteList.emplace_back("127.0.0.1");
      udp->maxInitialPeersRange = 32;
      qos.transport().user_transports.push_back(udp);
      // Discovery by unicast on loopback, so it works even where lo has no multicast.
      eprosima::fastrtps::rtps::Locator_t peer;
      eprosima::fastrtps::rtps::IPLocator::setIPv4(peer, 127, 0, 0, 1);
      qos.wire_protocol().builtin.initialPeersList.push_back(peer);
    }
  }
  participant_ =
      fdds::DomainParticipantFactory::get_instance()->create_participant(domain, qos);
  if (!participant_)
    throw std::runtime_error("DDS: cannot create a participant on domain " +
                             std::to_string(domain) +
                             (security ? " with the security identity '" + security->name +
                                             "' (" + security->certificate +
                                             "): are the credentials from the same CA and "
                                             "signed for this domain?"
                                       : std::string()));
  publisher_ = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  subscriber_ = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  if (!publisher_ || !subscriber_) throw std::runtime_error("DDS: cannot create publisher");
}

DdsNode::~DdsNode() {
  if (participant_) {
    participant_->delete_contained_entities();
    fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
  }
}

fdds::Topic& DdsNode::topic(const std::string& name, const std::string& type_name) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto found = topics_.find(name);
  if (found != topics_.end()) {
    if (found->second->get_type_name() != type_name)
      throw std::runtime_error("topic '" + name + "' is used with two types: " +
                               found->second->get_type_name() + " and " + type_name);
    return *found->second;
  }
  const MessageType* type = find_message_type(type_name);
  if (!type) throw std::runtime_error("topic '" + name + "': unknown type " + type_name);
  if (!participant_->find_type(type_name).get()) {
    fdds::TypeSupport support(type->make_type_support());
    if (support.register_type(participant_) != ReturnCode_t::RETCODE_OK)
      throw std::runtime_error("DDS: cannot register type " + type_name);
  }
  fdds::Topic* topic = participant_->create_topic(name, type_name, fdds::TOPIC_QOS_DEFAULT);
  if (!topic) throw std::runtime_error("DDS: cannot create topic '" + name + "'");
  topics_[name] = topic;
  return *topic;
}

namespace {
// A lockstep data-flow reader asks for the samples its writer wrote before the reader knew
// it. The two sides of a cross-process edge are matched separately: the writer's process
// may see the match, pass wait_for_peers() and write tick 0 before the reader's process has
// matched the writer, and a VOLATILE reader (Fast DDS's reader default) then drops that
// sample for good, so that both processes waited for each other until the lockstep timeout
// (4 of 40 back-to-back runs of system.one_vs_three_processes; 0 of 100 with this). The
// writer is TRANSIENT_LOCAL (Fast DDS's writer default, set here so that the pairing does
// not rest on a default) and keeps its KEEP_ALL history until every reader acknowledged
// it. Readers of topics written outside the deployment keep VOLATILE, which any writer
// offers.
bool keeps_samples_for_late_readers(const QosSettings& settings) {
  return settings.kind == QosKind::control && settings.mode == RunMode::lockstep &&
         !settings.foreign_writer;
}
fdds::DataWriterQos writer_qos(const QosSettings& settings) {
  fdds::DataWriterQos qos = fdds::DATAWRITER_QOS_DEFAULT;
  apply_common(settings, qos.reliability(), qos.history(), qos.resource_limits(),
               qos.liveliness(), qos.deadline());
  if (keeps_samples_for_late_readers(settings))
    qos.durability().kind = fdds::TRANSIENT_LOCAL_DURABILITY_QOS;
  return qos;
}
fdds::DataReaderQos reader_qos(const QosSettings& settings) {
  fdds::DataReaderQos qos = fdds::DATAREADER_QOS_DEFAULT;
  apply_common(settings, qos.reliability(), qos.history(), qos.resource_limits(),
               qos.liveliness(), qos.deadline());
  if (keeps_samples_for_late_readers(settings))
    qos.durability().kind = fdds::TRANSIENT_LOCAL_DURABILITY_QOS;
  return qos;
}
}  // namespace

void DdsNode::create_writer(Channel& channel, const QosSettings& settings) {
  fdds::Topic& t = topic(channel.topic(), channel.type_name());
  auto listener = std::make_unique<CountingWriterListener>(channel);
  channel.dds_writer = publisher_->create_datawriter(&t, writer_qos(settings), listener.get(),
                                                     fdds::StatusMask::publication_matched());
  if (!channel.dds_writer)
    throw std::runtime_error("DDS: cannot create the writer of '" + channel.topic() + "'");
  std::lock_guard<std::mutex> lock(mutex_);
  writer_listeners_.push_back(std::move(listener));
}

void DdsNode::create_reader(Channel& channel, const QosSettings& settings,
                            std::function<void()> on_data, PeerEventHandler on_peer_event) {
  fdds::Topic& t = topic(channel.topic(), channel.type_name());
  auto listener = std::make_unique<ChannelReaderListener>(channel, std::move(on_data),
                                                          std::move(on_peer_event));
  channel.dds_reader =
      subscriber_->create_datareader(&t, reader_qos(settings), listener.get());
  if (!channel.dds_reader)
    throw std::runtime_error("DDS: cannot create the reader of '" + channel.topic() + "'");
  std::lock_guard<std::mutex> lock(mutex_);
  reader_listeners_.push_back(std::move(listener));
}

fdds::DataWriter* DdsNode::create_plain_writer(const std::string& name,
                                              const std::string& type_name,
                                              const QosSettings& settings) {
  fdds::Topic& t = topic(name, type_name);
  fdds::DataWriter* writer = publisher_->create_datawriter(&t, writer_qos(settings));
  if (!writer) throw std::runtime_error("DDS: cannot create the writer of '" + name + "'");
  return writer;
}

fdds::DataReader* DdsNode::create_plain_reader(const std::string& name,
                                              const std::string& type_name,
                                              const QosSettings& settings,
                                              fdds::DataReaderListener* listener) {
  fdds::Topic& t = topic(name, type_name);
  fdds::DataReader* reader = subscriber_->create_datareader(&t, reader_qos(settings), listener);
  if (!reader) throw std::runtime_error("DDS: cannot create the reader of '" + name + "'");
  return reader;
}

}  // namespace foothold::runtime
