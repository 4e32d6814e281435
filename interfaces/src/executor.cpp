#include "foothold/runtime/executor.hpp"
#include "foothold/runtime/security.hpp"

#include <sched.h>
#include <sys/mman.h>

#include <algorithm>
#include <optional>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <set>
#include <sstream>

#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>

#include "foothold/messages.hpp"
#include "foothold/runtime/lockstep_ring.hpp"
#include "foothold/runtime/recording.hpp"

namespace fdds = eprosima::fastdds::dds;

namespace foothold::runtime {

struct Executor::BoundInput {
  PortDeclaration declaration;
  Channel* channel = nullptr;
  std::string topic;
  std::uint64_t writer_divisor = 1;
  bool remote = false;       // the writer is in another process (or outside the deployment)
  bool waited = false;       // lockstep waits for the expected tick
  std::uint64_t arrivals_seen = 0;      // Channel::arrivals() at the previous update
  DurationHistogram age;                // realtime, from another process: age of the sample used
  std::uint64_t lost_seen = 0;          // Channel::lost_samples() at the previous update
  std::uint64_t rejected_seen = 0;      // channel counts already reported
  std::uint64_t undecodable_seen = 0;
};

struct Executor::BoundOutput {
  PortDeclaration declaration;
  Channel* channel = nullptr;
  std::string topic;
  int record_channel = -1;   // MCAP channel id when recording
  int record_every = 1;      // keep at most one sample per record_every ticks
  std::uint64_t record_next_tick = 0;
};

struct Executor::Instance {
  const ComponentConfig* config = nullptr;
  std::string plugin;
  ComponentHandle handle;
  Declarations declarations;
  std::vector<BoundInput> inputs;
  std::vector<BoundOutput> outputs;
  LifecycleState state = LifecycleState::unconfigured;
  std::string message;
  DurationHistogram update_time;
  std::uint64_t updates = 0;
  std::uint64_t errors = 0;
  std::uint64_t rejected_samples = 0;   // dropped on its inputs (sample_check.hpp, bad CDR)
  std::uint64_t superseded_samples = 0; // arrived from another process, a newer one used
  std::uint64_t lost_samples = 0;       // written by another process, never arrived
  ConfigureContext context;
};

struct Executor::PendingSwap {
  std::string component;
  std::uint64_t at_tick = 0;
  std::unique_ptr<Instance> replacement;
  bool done = false;
  msg::ExecutorReply reply;
};

namespace {

/// The shared-memory name of the lockstep ring of a DDS writer (its GUID in hex).
std::string lockstep_ring_name(const Guid& writer) {
  static const char* const hex = "0123456789abcdef";
  std::string name = "/foothold-ring-";
  for (const std::uint8_t byte : writer) {
    name += hex[byte >> 4];
    name += hex[byte & 15];
  }
  return name;
}

class RequestListener final : public fdds::DataReaderListener {
 public:
  explicit RequestListener(std::function<void(const msg::ExecutorRequest&)> handler)
      : handler_(std::move(handler)) {}
  void on_data_available(fdds::DataReader* reader) override {
    msg::ExecutorRequest request;
    fdds::SampleInfo info;
    while (reader->take_next_sample(&request, &info) == ReturnCode_t::RETCODE_OK)
      if (info.valid_data) handler_(request);
  }

 private:
  std::function<void(const msg::ExecutorRequest&)> handler_;
};

msg::LifecycleState to_message(LifecycleState state) {
  switch (state) {
    case LifecycleState::unconfigured: return msg::STATE_UNCONFIGURED;
    case LifecycleState::inactive: return msg::STATE_INACTIVE;
    case LifecycleState::active: return msg::STATE_ACTIVE;
    case LifecycleState::error: return msg::STATE_ERROR;
    case LifecycleState::finalized: return msg::STATE_FINALIZED;
  }
  return msg::STATE_ERROR;
}

template <class Hook>
bool guarded(const char* hook, const std::string& component, std::string& message, Hook&& run) {
  try {
    run();
    return true;
  } catch (const std::exception& error) {
    message = std::string(hook) + " of component '" + component + "' failed: " + error.what();
  } catch (...) {
    message = std::string(hook) + " of component '" + component +
              "' failed: unknown exception";
  }
  return false;
}

}  // namespace

Executor::Executor(Deployment deployment, ExecutorOptions options)
    : deployment_(std::move(deployment)), options_(std::move(options)),
      loader_(options_.plugin_dirs) {
  clock_ = options_.clock ? options_.clock : std::make_shared<MonotonicClock>();
  if (!options_.process.empty() && !deployment_.find_process(options_.process))
    throw std::runtime_error(deployment_.file + ": no <process name=\"" + options_.process +
                             "\"> in deployment '" + deployment_.name + "'");
  process_label_ = options_.process.empty() ? deployment_.name : options_.process;
}

Executor::~Executor() {
  shutdown();
  // DDS goes before the plugins: its readers may still hold the plugins' listeners.
  dds_.reset();
  instances_.clear();
  retired_.clear();
}

void Executor::shutdown() {
  stop();
  service_running_ = false;
  if (service_thread_.joinable()) service_thread_.join();
  for (auto& instance : instances_) {
    std::string message;
    if (instance->state == LifecycleState::active) {
      guarded("deactivate", instance->config->name, message,
              [&] { instance->handle->deactivate(); });
      instance->state = LifecycleState::inactive;
    }
    if (instance->state != LifecycleState::unconfigured) {
      guarded("cleanup", instance->config->name, message, [&] { instance->handle->cleanup(); });
      instance->state = LifecycleState::unconfigured;
    }
  }
}

void Executor::notice(const std::string& text) const {
  if (options_.verbose) std::fprintf(stderr, "[%s] %s\n", process_label_.c_str(), text.c_str());
}

ComponentHandle Executor::instantiate(const std::string& plugin) {
  auto builtin = options_.builtin_plugins.find(plugin);
  if (builtin != options_.builtin_plugins.end())
    return ComponentHandle::owned(builtin->second());
  return loader_.create(plugin);
}

void Executor::build_graph() {
  const bool all_processes = options_.process.empty();
  // Declare every component of the deployment (also the other processes'), so that every
  // executor sees the same graph: topic writers, their periods, cross-process edges.
  struct Declared {
    const ComponentConfig* config;
    Declarations declarations;
    bool local;
  };
  std::vector<Declared> declared;
  for (const auto& process : deployment_.processes) {
    const bool local = all_processes || process.name == options_.process;
    for (const auto& config : process.components) {
      Declared d{&config, {}, local};
      ComponentHandle handle;
      try {
        handle = instantiate(config.plugin);
        handle->declare(d.declarations);
      } catch (const std::exception& error) {
        throw DeploymentError(deployment_.file, config.line,
                              "component '" + config.name + "': " + error.what());
      }
      for (const auto& [port, topic] : config.remaps) {
        bool found = false;
        for (const auto& p : d.declarations.ports()) found = found || p.name == port;
        if (!found) {
          std::string list;
          for (const auto& p : d.declarations.ports()) list += (list.empty() ? "" : ", ") + p.name;
          throw DeploymentError(deployment_.file, config.line,
                                "component '" + config.name + "' (plugin " + config.plugin +
                                    ") has no port '" + port + "' to remap; its ports: " + list);
        }
      }
      if (local) {
        auto instance = std::make_unique<Instance>();
        instance->config = &config;
        instance->plugin = handle.library() ? handle.library()->descriptor().name : config.plugin;
        instance->handle = std::move(handle);
        instance->declarations = d.declarations;
        instances_.push_back(std::move(instance));
      }
      declared.push_back(std::move(d));
    }
  }

  auto topic_of = [](const ComponentConfig& config, const PortDeclaration& port) {
    auto remap = config.remaps.find(port.name);
    return remap == config.remaps.end() ? port.name : remap->second;
  };

  // Writers and types, over the whole deployment.
  std::map<std::string, std::string> topic_type;
  std::map<std::string, const ComponentConfig*> topic_writer;
  for (const auto& d : declared) {
    for (const auto& port : d.declarations.ports()) {
      const std::string topic = topic_of(*d.config, port);
      if (!find_message_type(port.type_name))
        throw DeploymentError(deployment_.file, d.config->line,
                              "component '" + d.config->name + "': port '" + port.name +
                                  "' has unknown type " + port.type_name);
      auto known = topic_type.find(topic);
      if (known != topic_type.end() && known->second != port.type_name)
        throw DeploymentError(deployment_.file, d.config->line,
                              "topic '" + topic + "' is used with two types: " +
                                  known->second + " and " + port.type_name + " (port '" +
                                  port.name + "' of component '" + d.config->name + "')");
      topic_type[topic] = port.type_name;
      if (!port.is_input) {
        auto other = topic_writer.find(topic);
        if (other != topic_writer.end())
          throw DeploymentError(deployment_.file, d.config->line,
                                "topic '" + topic + "' has two writers: component '" +
                                    other->second->name + "' and component '" +
                                    d.config->name + "'");
        topic_writer[topic] = d.config;
        writer_divisor_[topic] = static_cast<std::uint64_t>(d.config->divisor);
        writer_process_[topic] = d.config->process;
      }
    }
  }
  for (const auto& d : declared) {
    if (d.local) continue;
    for (const auto& port : d.declarations.ports()) {
      if (!port.is_input) continue;
      const std::string topic = topic_of(*d.config, port);
      auto& list = remote_reader_processes_[topic];
      if (std::find(list.begin(), list.end(), d.config->process) == list.end())
        list.push_back(d.config->process);
    }
  }

  // The cross-process edges that take the lockstep link (lockstep_ring.hpp) rather than DDS:
  // every reader of the topic outside the writer's process waits for each tick (a synchronous
  // input), and all processes share this machine's memory. Each process decides the same from
  // the same file, so a writer and its readers agree without a word.
  const bool ring_possible = deployment_.mode == RunMode::lockstep && !all_processes &&
                             options_.use_dds && deployment_.lockstep_link == LockstepLink::shared_memory &&
                             deployment_.transport != Transport::lan && deployment_.security.dir.empty();
  if (ring_possible) {
    std::map<std::string, std::set<std::string>> reader_processes;
    std::set<std::string> unwaited;
    for (const auto& d : declared) {
      for (const auto& port : d.declarations.ports()) {
        const std::string topic = topic_of(*d.config, port);
        auto writer = writer_process_.find(topic);
        if (!port.is_input || writer == writer_process_.end() || writer->second == d.config->process)
          continue;
        reader_processes[topic].insert(d.config->process);
        if (!port.options.synchronous) unwaited.insert(topic);
      }
    }
    for (const auto& [topic, processes] : reader_processes)
      if (!unwaited.count(topic) && processes.size() <= LockstepRing::kMaxReaders)
        ring_topics_[topic] = static_cast<int>(processes.size());
  }

  // Channels and port bindings of the local components.
  for (auto& instance : instances_) {
    for (const auto& port : instance->declarations.ports()) {
      const std::string topic = topic_of(*instance->config, port);
      auto& channel = channels_[topic];
      if (!channel) channel = find_message_type(port.type_name)->make_channel(topic);
      if (port.is_input) {
        BoundInput input;
        input.declaration = port;
        input.channel = channel.get();
        input.topic = topic;
        auto writer = topic_writer.find(topic);
        if (writer == topic_writer.end()) {
          input.remote = true;   // fed from outside the deployment (a tool, another vendor)
          input.waited = false;
          if (std::find(external_inputs_.begin(), external_inputs_.end(), topic) ==
              external_inputs_.end())
            external_inputs_.push_back(topic);
        } else {
          input.writer_divisor = static_cast<std::uint64_t>(writer->second->divisor);
          input.remote = !all_processes && writer->second->process != options_.process;
          input.waited = port.options.synchronous;
        }
        instance->inputs.push_back(input);
      } else {
        instance->outputs.push_back({port, channel.get(), topic});
      }
    }
  }

  // Data-flow order: a component runs after the local writers of its delay-0 inputs.
  std::map<std::string, Instance*> by_name;
  for (auto& instance : instances_) by_name[instance->config->name] = instance.get();
  std::vector<std::unique_ptr<Instance>> ordered;
  std::set<const Instance*> placed;
  while (ordered.size() < instances_.size()) {
    bool progress = false;
    for (auto& instance : instances_) {
      if (!instance || placed.count(instance.get())) continue;
      bool ready = true;
      for (const auto& input : instance->inputs) {
        if (input.remote || input.declaration.options.delay != 0) continue;
        const Instance* writer = by_name[topic_writer[input.topic]->name];
        if (writer != instance.get() && !placed.count(writer)) ready = false;
      }
      if (ready) {
        placed.insert(instance.get());
        ordered.push_back(std::move(instance));
        progress = true;
      }
    }
    if (!progress) {
      std::string cycle;
      for (auto& instance : instances_)
        if (instance) cycle += (cycle.empty() ? "" : ", ") + instance->config->name;
      throw DeploymentError(deployment_.file, deployment_.processes.front().line,
                            "the data flow has a loop without delay among components: " + cycle +
                                "; give one input of the loop delay 1");
    }
  }
  instances_ = std::move(ordered);
}

void Executor::bind_ports(Instance& instance) {
  // Ports are matched by declaration index: bind every declared port of this instance.
  const auto& ports = instance.declarations.ports();
  std::size_t in = 0, out = 0;
  for (const auto& port : ports) {
    if (port.is_input) {
      port.port->bind(instance.inputs[in++].channel->slots());
    } else {
      port.port->bind(instance.outputs[out++].channel->slots());
    }
  }
}

void Executor::configure_instance(Instance& instance, const ComponentConfig& config,
                                  bool ignore_unknown_parameters, std::string* notes) {
  for (const auto& [name, value] : config.parameters) {
    const ParameterSpec* spec = instance.declarations.find_parameter(name);
    if (!spec) {
      if (ignore_unknown_parameters) {
        if (notes) *notes += "parameter '" + name + "' is not declared by " + instance.plugin +
                             " and was ignored; ";
        continue;
      }
      std::string list;
      for (const auto& p : instance.declarations.parameters())
        list += (list.empty() ? "" : ", ") + p.name;
      throw DeploymentError(deployment_.file, value.line,
                            "component '" + config.name + "' (plugin " + instance.plugin +
                                ") has no parameter '" + name + "'; its parameters: " +
                                (list.empty() ? "none" : list));
    }
    try {
      assign_parameter(*spec, value.value);
    } catch (const std::invalid_argument& error) {
      throw DeploymentError(deployment_.file, value.line,
                            "component '" + config.name + "': " + error.what());
    }
  }
  instance.context.component_name = config.name;
  instance.context.process_name = config.process;
  instance.context.base_period = deployment_.period;
  instance.context.divisor = config.divisor;
  instance.context.mode = deployment_.mode;
  instance.context.root_directory = deployment_.root_directory;
  bind_ports(instance);
  std::string message;
  if (!guarded("configure", config.name, message,
               [&] { instance.handle->configure(instance.context); })) {
    instance.state = LifecycleState::error;
    instance.message = message;
    throw std::runtime_error(message);
  }
  instance.state = LifecycleState::inactive;
}

void Executor::setup() {
  if (options_.use_dds) {
    // Participants first: Fast DDS threads inherit the scheduling of their creator, so they
    // must exist before the loop thread asks for real-time priority.
    std::optional<SecurityIdentity> identity;
    if (!deployment_.security.dir.empty()) {
      const std::string dir = security_directory(deployment_);
      if (create_missing_security_credentials(deployment_))
        notice("security: no credentials in " + dir + ": created test credentials there (a CA "
               "of their own; use `foothold security init` with your CA for a real robot)");
      // Merged processes share one participant: the first process's identity.
      identity = security_identity(
          dir, options_.process.empty() ? deployment_.processes.front().name : options_.process);
    }
    dds_ = std::make_unique<DdsNode>(deployment_.domain, deployment_.transport,
                                     "foothold/" + deployment_.name + "/" + process_label_,
                                     deployment_.statistics, identity ? &*identity : nullptr);
  }
  build_graph();
  if (!options_.record_path.empty()) open_recording_file();
  for (auto& instance : instances_)
    configure_instance(*instance, *instance->config, false, nullptr);

  if (dds_) {
    QosSettings control;
    control.mode = deployment_.mode;
    control.lockstep_timeout = deployment_.lockstep_timeout;
    for (auto& [topic, channel] : channels_) {
      bool local_writer = false;
      for (auto& instance : instances_)
        for (auto& output : instance->outputs) local_writer = local_writer || output.topic == topic;
      control.writer_period = deployment_.period * static_cast<double>(
                                  writer_divisor_.count(topic) ? writer_divisor_[topic] : 1);
      control.foreign_writer = !writer_divisor_.count(topic);
      if (local_writer) {
        dds_->create_writer(*channel, control);
        if (ring_topics_.count(topic)) {
          channel->lockstep_ring = LockstepRing::create(
              lockstep_ring_name(guid_of(channel->dds_writer->guid())),
              channel->max_serialized_size());
          std::string readers;
          for (const auto& process : remote_reader_processes_[topic]) readers += " " + process;
          notice("topic '" + topic + "': lockstep link through shared memory to process(es)" +
                 readers);
        }
      } else {
        dds_->create_reader(
            *channel, control, [this] { data_arrived_.notify_all(); },
            [this](const std::string& t, const std::string& what) { on_peer_event(t, what); });
      }
    }
    QosSettings status;
    status.kind = QosKind::status;
    status_writer_ = dds_->create_plain_writer(kStatusTopic,
                                               MessageTraits<msg::ComponentStatus>::type_name,
                                               status);
    QosSettings service;
    service.kind = QosKind::service;
    reply_writer_ = dds_->create_plain_writer(kReplyTopic,
                                              MessageTraits<msg::ExecutorReply>::type_name,
                                              service);
    auto* listener = new RequestListener([this](const msg::ExecutorRequest& request) {
      std::lock_guard<std::mutex> lock(request_mutex_);
      requests_.push_back(request);
    });
    request_listener_ = std::unique_ptr<void, void (*)(void*)>(
        listener, [](void* p) { delete static_cast<RequestListener*>(p); });
    request_writer_ = dds_->create_plain_writer(
        kRequestTopic, MessageTraits<msg::ExecutorRequest>::type_name, service);
    request_reader_ = dds_->create_plain_reader(
        kRequestTopic, MessageTraits<msg::ExecutorRequest>::type_name, service, listener);
    if (deployment_.mode == RunMode::lockstep) wait_for_peers();
  }
  for (const auto& topic : external_inputs_)
    notice("topic '" + topic + "' has no writer in the deployment: read as it comes "
           "(not waited for in lockstep)");

  for (auto& instance : instances_) {
    std::string message;
    if (!guarded("activate", instance->config->name, message,
                 [&] { instance->handle->activate(); })) {
      instance->state = LifecycleState::error;
      instance->message = message;
      throw std::runtime_error(message);
    }
    instance->state = LifecycleState::active;
  }
  if (dds_ && deployment_.mode == RunMode::realtime) agree_start();
  service_running_ = true;
  service_thread_ = std::thread([this] { service_loop(); });
}

namespace {
std::int64_t unix_now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}
}  // namespace

void Executor::announce_start(std::int64_t unix_ns, const char* state) {
  msg::ExecutorRequest request;
  request.kind(msg::REQUEST_START);
  request.client(peer_client_name());
  request.at_tick(static_cast<std::uint64_t>(unix_ns));
  request.plugin(state);
  static_cast<fdds::DataWriter*>(request_writer_)->write(&request);
}

void Executor::agree_start() {
  // A process with peers in other processes starts its tick 0 when they do: each proposes an
  // instant a little ahead, and the latest proposal wins once every process has been heard;
  // a process that joins executors already running takes their instant, on their tick grid.
  if (options_.process.empty() || (writer_process_.empty() && remote_reader_processes_.empty()))
    return;   // one executor runs the whole deployment, or this process talks to no other
  wait_for_peers();
  std::set<std::string> others;
  for (const auto& p : deployment_.processes)
    if (p.name != process_label_) others.insert(p.name);
  const std::string prefix = "foothold-executor/" + deployment_.name + "/";
  const std::int64_t proposal = unix_now_ns() + 300'000'000;   // ahead of the slowest word
  std::map<std::string, std::int64_t> proposals;
  std::int64_t agreed = 0;
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::duration<double>(deployment_.lockstep_timeout);
  for (;;) {
    announce_start(proposal, "proposal");
    std::vector<msg::ExecutorRequest> pending;
    {
      std::lock_guard<std::mutex> lock(request_mutex_);
      pending.swap(requests_);
    }
    for (const auto& request : pending) {
      const std::string client = request.client().to_string();
      if (request.kind() != msg::REQUEST_START || client.rfind(prefix, 0) != 0) {
        std::lock_guard<std::mutex> lock(request_mutex_);
        requests_.push_back(request);   // for the service thread
        continue;
      }
      const auto at = static_cast<std::int64_t>(request.at_tick());
      if (request.plugin().to_string() == "agreed") agreed = at;
      else proposals[client.substr(prefix.size())] = at;
    }
    bool heard_all = true;
    for (const auto& name : others) heard_all = heard_all && proposals.count(name);
    if (agreed || heard_all) break;
    if (std::chrono::steady_clock::now() > deadline) {
      std::string missing;
      for (const auto& name : others)
        if (!proposals.count(name)) missing += " " + name;
      throw std::runtime_error("realtime start: no word from process(es)" + missing + " within " +
                               std::to_string(deployment_.lockstep_timeout) +
                               " s; are all processes of the deployment running?");
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  std::int64_t start = agreed;
  if (!start) {
    start = proposal;
    for (const auto& [name, at] : proposals) start = std::max(start, at);
  }
  agreed_start_unix_ns_ = start;
  has_agreed_start_ = true;
  // The others may not have heard our proposal yet: say the outcome, which they adopt.
  announce_start(start, "agreed");
  const std::int64_t ahead_ms = (start - unix_now_ns()) / 1'000'000;
  std::string peers;
  for (const auto& name : others) peers += " " + name;
  if (!agreed)
    notice("realtime start agreed with" + peers + ": tick 0 in " + std::to_string(ahead_ms) + " ms");
  else if (ahead_ms >= 0)
    notice("realtime start as agreed by the other processes: tick 0 in " + std::to_string(ahead_ms) + " ms");
  else
    notice("realtime start: joining the running processes on their tick grid");
}

void Executor::wait_for_peers() {
  // In lockstep no sample may be lost, and in real time every process starts with its peers:
  // wait until every cross-process edge is matched.
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::duration<double>(deployment_.lockstep_timeout);
  for (;;) {
    std::string missing;
    for (auto& [topic, channel] : channels_) {
      if (channel->dds_writer) {
        auto readers = remote_reader_processes_.find(topic);
        const int needed = readers == remote_reader_processes_.end()
                               ? 0
                               : static_cast<int>(readers->second.size());
        if (channel->matched_readers.load() < needed)
          missing += " '" + topic + "' (readers in other processes)";
        else if (channel->lockstep_ring && channel->lockstep_ring->attached_readers() < ring_topics_[topic])
          missing += " '" + topic + "' (readers of its lockstep link)";
      } else if (channel->dds_reader && writer_process_.count(topic)) {
        fdds::SubscriptionMatchedStatus status;
        channel->dds_reader->get_subscription_matched_status(status);
        if (status.current_count < 1)
          missing += " '" + topic + "' (writer in process " + writer_process_[topic] + ")";
        else if (ring_topics_.count(topic) && !channel->lockstep_ring)
          attach_lockstep_ring(*channel, missing);
      }
    }
    if (missing.empty()) {
      // Every reader has its place: the names go, so that a process killed from now on
      // leaves nothing behind in /dev/shm.
      for (auto& [topic, channel] : channels_)
        if (channel->dds_writer && channel->lockstep_ring) channel->lockstep_ring->unlink();
      return;
    }
    if (std::chrono::steady_clock::now() > deadline)
      throw std::runtime_error(std::string(deployment_.mode == RunMode::lockstep ? "lockstep" : "realtime start") +
                               ": the peers of topics" + missing + " did not appear "
                               "within " + std::to_string(deployment_.lockstep_timeout) +
                               " s; are all processes of the deployment running?");
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

void Executor::attach_lockstep_ring(Channel& channel, std::string& missing) {
  // The writer names its ring after its DDS GUID, which this reader learnt by matching it.
  std::string why = "its writer has not created it yet";
  for (const Guid& writer : channel.matched_writers()) {
    channel.lockstep_ring = LockstepRing::attach(lockstep_ring_name(writer), &why);
    if (channel.lockstep_ring) {
      notice("topic '" + channel.topic() + "': lockstep link through shared memory from process " +
             writer_process_[channel.topic()]);
      return;
    }
  }
  missing += " '" + channel.topic() + "' (lockstep link from process " +
             writer_process_[channel.topic()] + ": " + why +
             "; do both processes run with the same --transport?)";
}

void Executor::write_to_lockstep_ring(Channel& channel) {
  LockstepRing& ring = *channel.lockstep_ring;
  std::size_t capacity = 0;
  std::uint8_t* slot = ring.next_slot(&capacity);
  const auto start = std::chrono::steady_clock::now();
  while (!slot) {   // a reader is LockstepRing::kSlots samples behind: lockstep back-pressure
    if (stop_requested_ || tick_ >= stop_at_tick_) return;
    if (std::chrono::steady_clock::now() - start >
        std::chrono::duration<double>(deployment_.lockstep_timeout))
      throw std::runtime_error("lockstep: topic '" + channel.topic() + "': its readers (process ids " +
                               ring.reader_pids() + ") took none of its last " +
                               std::to_string(LockstepRing::kSlots) + " samples within " +
                               std::to_string(deployment_.lockstep_timeout) + " s");
    ring.wait_for_space(std::chrono::milliseconds(20));
    slot = ring.next_slot(&capacity);
  }
  const std::size_t length = channel.serialize_newest_into(slot, capacity);
  if (length == 0)
    throw std::runtime_error("lockstep: topic '" + channel.topic() +
                             "': the newest sample could not be serialized into its ring");
  ring.publish(length);
}

void Executor::on_peer_event(const std::string& topic, const std::string& what) {
  bool repeated = false;
  {
    std::lock_guard<std::mutex> lock(peer_mutex_);
    auto& last = lost_peers_[topic];
    repeated = last == what;   // a silent writer misses every deadline: say it once
    last = what;
  }
  if (running_ && !repeated) notice("topic '" + topic + "': " + what);
  data_arrived_.notify_all();
}

bool Executor::gather_inputs(Instance& instance, std::uint64_t tick) {
  const bool lockstep = deployment_.mode == RunMode::lockstep;
  const auto spin = std::chrono::nanoseconds(static_cast<std::int64_t>(deployment_.lockstep_spin * 1e9));
  for (auto& input : instance.inputs) {
    const auto delay = static_cast<std::uint64_t>(input.declaration.options.delay);
    const bool has_expected = tick >= delay;
    const std::uint64_t target = has_expected ? tick - delay : 0;
    const std::uint64_t expected = (target / input.writer_divisor) * input.writer_divisor;
    if (input.remote && input.channel->dds_reader) {
      // Ticks only mean the same thing across processes in lockstep.
      const bool respect_ticks = lockstep && input.waited;
      LockstepRing* ring = input.channel->lockstep_ring.get();
      if (ring) {   // the samples come by the ring; DDS only carries copies for the tools
        input.channel->discard(*input.channel->dds_reader);
        input.channel->receive(*ring, target);
      } else {
        input.channel->receive(*input.channel->dds_reader, target, respect_ticks);
      }
      if (lockstep && input.waited && has_expected) {
        const auto start = std::chrono::steady_clock::now();
        std::uint64_t newest = 0;
        while (!input.channel->newest_tick(&newest) || newest < expected) {
          if (stop_requested_ || tick >= stop_at_tick_) return false;
          {
            std::lock_guard<std::mutex> lock(peer_mutex_);
            auto lost = lost_peers_.find(input.topic);
            if (lost != lost_peers_.end() && lost->second.find("deadline") == std::string::npos)
              throw std::runtime_error("lockstep: waiting for topic '" + input.topic +
                                       "' tick " + std::to_string(expected) + " from process " +
                                       writer_process_[input.topic] + ": " + lost->second);
          }
          if (std::chrono::steady_clock::now() - start >
              std::chrono::duration<double>(deployment_.lockstep_timeout))
            throw std::runtime_error(
                "lockstep: no sample of tick " + std::to_string(expected) + " on topic '" +
                input.topic + "' (writer in process " + writer_process_[input.topic] +
                ") within " + std::to_string(deployment_.lockstep_timeout) + " s");
          if (ring) {
            ring->wait_for_sample(spin, std::chrono::milliseconds(20));
            input.channel->receive(*ring, target);
            continue;
          }
          std::unique_lock<std::mutex> lock(data_mutex_);
          data_arrived_.wait_for(lock, std::chrono::milliseconds(20));
          lock.unlock();
          input.channel->receive(*input.channel->dds_reader, target, true);
        }
      }
    }
    if (input.remote) count_rejections(instance, input);
    std::uint64_t found = 0;
    const void* sample = nullptr;
    if (has_expected) {
      const std::uint64_t max_tick =
          input.remote && (!lockstep || !input.waited) ? ~0ull : target;
      sample = input.channel->at_most(max_tick, &found);
    }
    if (input.remote && (!lockstep || !input.waited)) {
      // Unsynchronised input: its ticks are the writer's own; "fresh" means "arrived since
      // this input's previous update" (another reader of the channel may have received it).
      const std::uint64_t arrivals = input.channel->arrivals() - input.arrivals_seen;
      const bool arrived = arrivals > 0;
      input.arrivals_seen = input.channel->arrivals();
      count_losses(instance, input, arrivals);
      if (sample && !lockstep && writer_process_.count(input.topic)) {
        const std::int64_t written = input.channel->newest_source_time_ns();
        const std::int64_t now = std::chrono::duration_cast<std::chrono::nanoseconds>(
                                     std::chrono::system_clock::now().time_since_epoch()).count();
        if (written > 0 && now >= written) {
          std::lock_guard<std::mutex> lock(stats_mutex_);
          input.age.add(now - written);
        }
      }
      input.declaration.port->set_current(sample, found, arrived ? found : found + 1);
    } else {
      if (input.remote) count_losses(instance, input, 0);   // lockstep: every sample is used
      input.declaration.port->set_current(sample, found, expected);
    }
  }
  return true;
}

void Executor::count_rejections(Instance& instance, BoundInput& input) {
  const Channel& channel = *input.channel;
  const std::uint64_t rejected = channel.rejected_samples();
  const std::uint64_t undecodable = channel.undecodable_samples();
  if (rejected == input.rejected_seen && undecodable == input.undecodable_seen) return;
  const std::uint64_t added = (rejected - input.rejected_seen) + (undecodable - input.undecodable_seen);
  // Said on the first rejection of an input and then at every power of ten, so that a
  // flood of bad samples cannot turn the tick thread into a logger.
  const std::uint64_t before = input.rejected_seen + input.undecodable_seen;
  bool say = before == 0;
  for (std::uint64_t decade = 10; decade <= before + added && !say; decade *= 10)
    say = decade > before;
  if (say) {
    std::string what = rejected != input.rejected_seen
                           ? std::string("rejected a sample (") + channel.last_rejection() + ")"
                           : "dropped a sample whose CDR could not be decoded (type " +
                                 channel.type_name() + ")";
    notice("topic '" + input.topic + "' read by '" + instance.config->name + "': " + what +
           "; " + std::to_string(rejected) + " rejected, " + std::to_string(undecodable) +
           " undecodable so far");
  }
  input.rejected_seen = rejected;
  input.undecodable_seen = undecodable;
  std::lock_guard<std::mutex> lock(stats_mutex_);
  instance.rejected_samples += added;
}

void Executor::count_losses(Instance& instance, BoundInput& input, std::uint64_t arrivals) {
  const std::uint64_t lost = input.channel->lost_samples() - input.lost_seen;
  input.lost_seen = input.channel->lost_samples();
  if (arrivals <= 1 && lost == 0) return;
  std::lock_guard<std::mutex> lock(stats_mutex_);
  if (arrivals > 1) instance.superseded_samples += arrivals - 1;   // the newest one is used
  instance.lost_samples += lost;
}

void Executor::publish_outputs(Instance& instance) {
  for (auto& output : instance.outputs) {
    if (!output.declaration.port->published()) continue;
    Channel& channel = *output.channel;
    // With a lockstep ring, DDS writes only for readers beyond the ring's (the tools).
    int ring_readers = 0;
    if (channel.lockstep_ring) {
      write_to_lockstep_ring(channel);
      ring_readers = channel.lockstep_ring->attached_readers();
    }
    if (channel.dds_writer && channel.matched_readers.load() > ring_readers) {
      if (!channel.write_newest(*channel.dds_writer))
        notice("topic '" + output.topic + "': DDS write failed");
    }
    if (recorder_ && output.record_channel >= 0)
      record(channel, output);
  }
}

void Executor::open_recording_file() {
  recorder_ = open_recording(options_.record_path, deployment_, options_.process);
  mcap::Writer& writer = recorder_->writer();
  std::map<std::string, std::uint16_t> schemas, channels;
  for (auto& instance : instances_) {
    for (auto& output : instance->outputs) {
      const int every = options_.record_all ? 1 : deployment_.record.every_for(output.topic);
      if (every == 0) continue;
      output.record_every = every;
      const std::string& type = output.channel->type_name();
      if (!schemas.count(type)) schemas[type] = writer.add_schema(type, "omgidl", idl_schema_text(type));
      if (!channels.count(output.topic))
        channels[output.topic] = writer.add_channel(schemas[type], output.topic, "cdr");
      output.record_channel = channels[output.topic];
    }
  }
  if (options_.on_recording_open) options_.on_recording_open(*recorder_, deployment_);
  recorder_->start();
  notice("recording to " + options_.record_path);
}

void Executor::record(Channel& channel, BoundOutput& output) {
  // At most one sample per `record_every` ticks: dense topics are thinned, sparse ones (a
  // command sent now and then) are all kept.
  std::uint64_t tick = 0;
  if (!channel.newest_tick(&tick) || tick < output.record_next_tick) return;
  output.record_next_tick = tick + static_cast<std::uint64_t>(output.record_every);
  const int record_channel = output.record_channel;
  const std::size_t size = channel.serialized_size_newest();
  std::uint8_t* into = recorder_->reserve(size);
  if (!into) return;   // failed: the loop's check() stops the run with the reason
  const std::size_t written = channel.serialize_newest_into(into, size);
  if (written == 0) {   // never silently: the run stops, naming the topic
    recorder_->fail("topic '" + channel.topic() + "': the sample of tick " + std::to_string(tick) +
                    " could not be serialized");
    return;
  }
  const auto log_time = static_cast<std::uint64_t>(
      static_cast<double>(tick) * deployment_.period * 1e9 + 0.5);
  recorder_->commit(static_cast<std::uint16_t>(record_channel), log_time, written);
}

void Executor::apply_due_swap(std::uint64_t tick) {
  // A swap asked for a given tick lands on that very tick, so that a lockstep run with a swap
  // is reproducible: the loop waits for the mutex, which the asking thread holds only for
  // moments. A swap asked for "the next boundary" takes the first tick the mutex is free.
  const std::uint64_t due = scheduled_swap_tick_.load();
  std::unique_lock<std::mutex> lock(swap_mutex_, std::defer_lock);
  if (due != 0 && due <= tick) lock.lock();
  else if (!lock.try_lock()) return;
  if (!pending_swap_ || pending_swap_->done) return;
  PendingSwap& swap = *pending_swap_;
  if (swap.at_tick > tick) return;
  if (swap.at_tick != 0 && swap.at_tick < tick) {   // never late: refused (swap() re-checks too)
    swap.reply.accepted(false);
    swap.reply.message("swap refused: tick " + std::to_string(swap.at_tick) + " passed (now " +
                       std::to_string(tick) + "); the old instance keeps running");
    swap.done = true;
    swap_done_.notify_all();
    return;
  }
  for (auto& slot : instances_) {
    if (slot->config->name != swap.component) continue;
    Instance& old_instance = *slot;
    Instance& fresh = *swap.replacement;
    std::string message;
    std::string note;
    SavedState state;
    bool handed_over = false;
    guarded("save_state", swap.component, message, [&] {
      if (old_instance.handle->save_state(state))
        handed_over = fresh.handle->restore_state(state);
    });
    if (!message.empty()) note = message + "; the new instance starts fresh. ";
    message.clear();
    if (!guarded("activate", swap.component, message, [&] { fresh.handle->activate(); })) {
      swap.reply.accepted(false);
      swap.reply.message(("swap refused, " + message + "; the old instance keeps running")
                             .substr(0, 1000));
      swap.done = true;
      swap_done_.notify_all();
      return;
    }
    fresh.state = LifecycleState::active;
    fresh.updates = 0;
    {
      std::lock_guard<std::mutex> stats_lock(stats_mutex_);
      std::swap(slot, swap.replacement);   // the old one is now in swap.replacement
    }
    swap.reply.accepted(true);
    swap.reply.applied_tick(tick);
    swap.reply.message((note + "component '" + swap.component + "' now runs plugin " +
                        slot->plugin + (handed_over ? " (state handed over)" : " (fresh state)"))
                           .substr(0, 1000));
    swap.done = true;
    swap_done_.notify_all();
    return;
  }
}

msg::ExecutorReply Executor::swap(const std::string& component, const std::string& plugin,
                                  std::uint64_t at_tick) {
  msg::ExecutorReply reply;
  reply.process(process_label_);
  reply.accepted(false);
  auto refuse = [&](const std::string& why) {
    reply.message(why.substr(0, 1000));
    return reply;
  };
  Instance* current = nullptr;
  for (auto& instance : instances_)
    if (instance->config->name == component) current = instance.get();
  if (!current) return refuse("no component '" + component + "' in process " + process_label_);
  if (current->state != LifecycleState::active)
    return refuse("component '" + component + "' is " + to_string(current->state));
  if (at_tick != 0 && at_tick <= tick_.load())
    return refuse("tick " + std::to_string(at_tick) + " has passed (now " +
                  std::to_string(tick_.load()) + ")");

  // Build and configure the replacement off the loop.
  auto fresh = std::make_unique<Instance>();
  fresh->config = current->config;
  fresh->plugin = plugin;
  std::string notes;
  try {
    fresh->handle = instantiate(plugin);
    // Report the plugin by its own name (a path given to `swap` may be long).
    if (fresh->handle.library()) fresh->plugin = fresh->handle.library()->descriptor().name;
    fresh->handle->declare(fresh->declarations);
    const auto& old_ports = current->declarations.ports();
    const auto& new_ports = fresh->declarations.ports();
    bool same = old_ports.size() == new_ports.size();
    for (std::size_t i = 0; same && i < old_ports.size(); ++i)
      same = old_ports[i].name == new_ports[i].name &&
             old_ports[i].type_name == new_ports[i].type_name &&
             old_ports[i].is_input == new_ports[i].is_input &&
             old_ports[i].options.delay == new_ports[i].options.delay;
    if (!same)
      return refuse("swap refused: plugin " + plugin + " does not declare the same ports as " +
                    current->plugin + " (names, types, directions and delays must match)");
    fresh->inputs = current->inputs;
    fresh->outputs = current->outputs;
    for (std::size_t i = 0, in = 0, out = 0; i < new_ports.size(); ++i) {
      if (new_ports[i].is_input) fresh->inputs[in++].declaration.port = new_ports[i].port;
      else fresh->outputs[out++].declaration.port = new_ports[i].port;
    }
    configure_instance(*fresh, *current->config, true, &notes);
  } catch (const std::exception& error) {
    return refuse(std::string("swap refused: ") + error.what() +
                  "; the old instance keeps running");
  }

  std::unique_lock<std::mutex> lock(swap_mutex_);
  if (pending_swap_ && !pending_swap_->done) return refuse("another swap is in progress");
  pending_swap_ = std::make_unique<PendingSwap>();
  pending_swap_->component = component;
  pending_swap_->at_tick = at_tick;
  pending_swap_->replacement = std::move(fresh);
  pending_swap_->reply = reply;
  // Scheduled first, then the tick checked again (loading the plugin took time): the loop
  // stores its tick before it looks for a due swap, so either it waits for this swap at
  // at_tick, or this thread sees that at_tick has begun and refuses.
  scheduled_swap_tick_ = at_tick;
  if (at_tick != 0 && at_tick <= tick_.load()) {
    pending_swap_.reset();
    scheduled_swap_tick_ = 0;
    return refuse("swap refused: tick " + std::to_string(at_tick) + " passed while the plugin was loaded (now " +
                  std::to_string(tick_.load()) + "); the old instance keeps running");
  }
  while (!pending_swap_->done) {
    if (!running_ && !service_running_) {
      pending_swap_.reset();
      scheduled_swap_tick_ = 0;
      return refuse("the executor stopped before the swap");
    }
    swap_done_.wait_for(lock, std::chrono::milliseconds(50));
    if (!running_ && tick_.load() > 0 && !pending_swap_->done) {
      pending_swap_.reset();
      scheduled_swap_tick_ = 0;
      return refuse("the run ended before the swap could take effect");
    }
  }
  scheduled_swap_tick_ = 0;
  msg::ExecutorReply result = pending_swap_->reply;
  if (!notes.empty()) result.message((result.message().to_string() + "; " + notes).substr(0, 1000));
  // The replaced instance (or the refused replacement) is retired here, off the loop.
  std::unique_ptr<Instance> retired = std::move(pending_swap_->replacement);
  pending_swap_.reset();
  lock.unlock();
  if (retired && retired->state == LifecycleState::active) {
    std::string message;
    guarded("deactivate", component, message, [&] { retired->handle->deactivate(); });
    guarded("cleanup", component, message, [&] { retired->handle->cleanup(); });
  } else if (retired) {
    std::string message;
    guarded("cleanup", component, message, [&] { retired->handle->cleanup(); });
  }
  return result;
}

std::string Executor::peer_client_name() const {
  return "foothold-executor/" + deployment_.name + "/" + process_label_;
}

void Executor::handle_request(const msg::ExecutorRequest& request) {
  if (request.kind() == msg::REQUEST_START) {
    // A process of this deployment that starts (or restarts) asks when tick 0 was.
    const std::string prefix = "foothold-executor/" + deployment_.name + "/";
    if (has_agreed_start_ && request.client().to_string().rfind(prefix, 0) == 0 &&
        request.plugin().to_string() == "proposal")
      announce_start(agreed_start_unix_ns_, "agreed");
    return;
  }
  const std::string component = request.component_name().to_string();
  // accept_requests="false": only the deployment's own executors (a stop that ends a
  // multi-process run together) are heard. The client name is not authenticated: without DDS
  // Security anyone on the domain can still claim it.
  const std::string client = request.client().to_string();
  const std::string own_prefix = "foothold-executor/" + deployment_.name + "/";
  if (!deployment_.accept_requests && client.rfind(own_prefix, 0) != 0) {
    notice("refused a " + std::string(request.kind() == msg::REQUEST_STOP ? "stop" : "swap") +
           " request from '" + client + "' (accept_requests=\"false\")");
    if (request.kind() == msg::REQUEST_STOP) return;
    bool hosted = false;
    for (auto& instance : instances_) hosted = hosted || instance->config->name == component;
    msg::ExecutorReply reply;
    reply.accepted(false);
    reply.hosted(hosted);
    reply.message("process " + process_label_ + " refuses requests (accept_requests=\"false\")");
    reply.request_id(request.request_id());
    reply.client(request.client());
    reply.process(process_label_);
    if (reply_writer_) static_cast<fdds::DataWriter*>(reply_writer_)->write(&reply);
    return;
  }
  if (request.kind() == msg::REQUEST_STOP) {
    if (component.empty() || deployment_.find_component(component)) {
      const std::uint64_t at = request.at_tick() ? request.at_tick() : tick_.load();
      std::uint64_t current = stop_at_tick_.load();
      while (at < current && !stop_at_tick_.compare_exchange_weak(current, at)) {
      }
      data_arrived_.notify_all();
    }
    return;
  }
  bool local = false;
  for (auto& instance : instances_) local = local || instance->config->name == component;
  msg::ExecutorReply reply;
  if (local) {
    reply = swap(component, request.plugin().to_string(), request.at_tick());
    reply.hosted(true);
  } else {
    // Say so, so that a client learns at once when no executor hosts the component.
    reply.hosted(false);
    reply.accepted(false);
    reply.message("no component '" + component + "' in process " + process_label_);
  }
  reply.request_id(request.request_id());
  reply.client(request.client());
  reply.process(process_label_);
  if (reply_writer_) static_cast<fdds::DataWriter*>(reply_writer_)->write(&reply);
  if (local) notice(std::string("swap ") + component + " -> " + request.plugin().to_string() + ": " +
         reply.message().to_string());
}

void Executor::publish_status() {
  if (!status_writer_) return;
  auto* writer = static_cast<fdds::DataWriter*>(status_writer_);
  for (const auto& report : reports()) {
    msg::ComponentStatus status;
    status.tick(tick_.load());
    status.sim_time(static_cast<double>(tick_.load()) * deployment_.period);
    status.process(process_label_);
    status.component_name(report.name);
    status.plugin(report.plugin.substr(0, 63));
    status.state(to_message(report.state));
    status.divisor(static_cast<std::uint32_t>(report.divisor));
    status.period(deployment_.period * report.divisor);
    status.updates(report.updates);
    status.update_p50(report.update_p50);
    status.update_p99(report.update_p99);
    status.update_max(report.update_max);
    status.overruns(overruns_.load());
    status.errors(report.errors);
    status.rejected_samples(report.rejected_samples);
    status.superseded_samples(report.superseded_samples);
    status.lost_samples(report.lost_samples);
    for (const auto& age : report.input_ages) {
      if (status.input_ages().size() >= 16) break;
      msg::InputAge out;
      out.topic(age.topic.substr(0, 63));
      out.samples(age.samples);
      out.p50(age.p50);
      out.p99(age.p99);
      out.max(age.max);
      status.input_ages().push_back(out);
    }
    status.message(report.message.substr(0, 255));
    writer->write(&status);
  }
}

void Executor::service_loop() {
  auto next_status = std::chrono::steady_clock::now();
  while (service_running_) {
    std::vector<msg::ExecutorRequest> pending;
    {
      std::lock_guard<std::mutex> lock(request_mutex_);
      pending.swap(requests_);
    }
    for (const auto& request : pending) handle_request(request);
    if (std::chrono::steady_clock::now() >= next_status) {
      publish_status();
      next_status += std::chrono::duration_cast<std::chrono::steady_clock::duration>(
          std::chrono::duration<double>(options_.status_interval));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

std::vector<ComponentReport> Executor::reports() const {
  std::lock_guard<std::mutex> lock(stats_mutex_);
  std::vector<ComponentReport> out;
  for (const auto& instance : instances_) {
    ComponentReport report;
    report.name = instance->config->name;
    report.plugin = instance->plugin;
    report.state = instance->state;
    report.divisor = instance->config->divisor;
    report.updates = instance->updates;
    report.errors = instance->errors;
    report.rejected_samples = instance->rejected_samples;
    report.superseded_samples = instance->superseded_samples;
    report.lost_samples = instance->lost_samples;
    for (const auto& input : instance->inputs)
      if (input.age.count() > 0)
        report.input_ages.push_back({input.topic, input.age.count(), input.age.quantile(0.5),
                                     input.age.quantile(0.99), input.age.max()});
    report.update_p50 = instance->update_time.quantile(0.5);
    report.update_p99 = instance->update_time.quantile(0.99);
    report.update_max = instance->update_time.max();
    report.message = instance->message.empty() ? instance->handle->message() : instance->message;
    out.push_back(report);
  }
  return out;
}

std::vector<std::string> Executor::execution_order() const {
  std::vector<std::string> names;
  for (const auto& instance : instances_) names.push_back(instance->config->name);
  return names;
}

void Executor::stop() {
  stop_requested_ = true;
  data_arrived_.notify_all();
}

void Executor::fail(RunResult& result, const std::string& why) {
  result.failed = true;
  result.failure = why;
  result.stopped_by = "error";
  notice("run failed: " + why);
  broadcast_stop(tick_.load());
}

void Executor::broadcast_stop(std::uint64_t at_tick) {
  // The other executors of a multi-process deployment stop too instead of waiting for us.
  if (!request_writer_) return;
  msg::ExecutorRequest request;
  request.kind(msg::REQUEST_STOP);
  request.client(peer_client_name());
  request.at_tick(at_tick == 0 ? 1 : at_tick);
  static_cast<fdds::DataWriter*>(request_writer_)->write(&request);
}

RunResult Executor::run() {
  RunResult result;
  const bool realtime = deployment_.mode == RunMode::realtime;
  // A run continues where the previous one stopped: max_ticks more ticks, or up to the
  // deployment's duration.
  const std::uint64_t first_tick = next_tick_;
  const std::uint64_t end_tick =
      options_.max_ticks ? first_tick + options_.max_ticks : deployment_.tick_count();
  // The scheduling of the process this executor runs; when it runs several <process>es
  // merged, the highest priority asked for and no CPU pinning.
  const ProcessConfig* process =
      !options_.process.empty()          ? deployment_.find_process(options_.process)
      : deployment_.processes.size() == 1 ? &deployment_.processes.front()
                                          : nullptr;

  if (realtime) {
    int priority = process ? process->priority : 0;
    if (!process)
      for (const auto& p : deployment_.processes) priority = std::max(priority, p.priority);
    if (priority > 0) {
      sched_param param{};
      param.sched_priority = priority;
      if (sched_setscheduler(0, SCHED_FIFO, &param) != 0)
        notice(std::string("notice: SCHED_FIFO priority ") + std::to_string(priority) +
               " not granted (" + std::strerror(errno) + "); running with normal scheduling");
      if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0)
        notice(std::string("notice: mlockall failed (") + std::strerror(errno) +
               "); page faults may delay ticks");
    } else {
      notice("notice: no real-time priority requested (<process priority=\"N\">): running "
             "with normal scheduling");
    }
    if (process && process->cpu >= 0) {
      cpu_set_t set;
      CPU_ZERO(&set);
      CPU_SET(process->cpu, &set);
      if (sched_setaffinity(0, sizeof(set), &set) != 0)
        notice("notice: cannot pin the loop to CPU " + std::to_string(process->cpu));
    }
  }

  running_ = true;
  const std::int64_t period_ns = static_cast<std::int64_t>(deployment_.period * 1e9 + 0.5);
  std::int64_t start_ns = clock_->now_ns();
  std::uint64_t tick = first_tick;
  if (realtime && has_agreed_start_ && first_tick == 0) {
    // The agreed instant of tick 0 on this machine's monotonic clock; a process that comes
    // after it (a restart) skips the ticks already past and keeps the grid.
    const std::int64_t zero = start_ns + (agreed_start_unix_ns_ - unix_now_ns());
    const std::int64_t past = start_ns - zero;
    const std::uint64_t skipped = past > 0 ? static_cast<std::uint64_t>(past / period_ns + 1) : 0;
    tick = skipped;
    start_ns = zero + static_cast<std::int64_t>(skipped) * period_ns;
    if (skipped) notice("realtime start: joined at tick " + std::to_string(skipped));
  }
  std::int64_t deadline_ns = start_ns;
  const std::uint64_t start_tick = tick;
  result.stopped_by = "duration";
  try {
    for (; end_tick == 0 || tick < end_tick; ++tick) {
      if (stop_requested_) {
        result.stopped_by = "request";
        break;
      }
      if (tick >= stop_at_tick_.load()) {
        result.stopped_by = "request";
        break;
      }
      if (realtime) {
        clock_->sleep_until(deadline_ns);
        const std::int64_t late = clock_->now_ns() - deadline_ns;
        result.period_error.add(late < 0 ? -late : late);
      }
      tick_ = tick;
      apply_due_swap(tick);
      const Tick info_base{tick, static_cast<double>(tick) * deployment_.period, 0.0};
      bool stop_now = false;
      for (auto& slot : instances_) {
        Instance& instance = *slot;
        if (instance.state != LifecycleState::active) continue;
        if (tick % static_cast<std::uint64_t>(instance.config->divisor) != 0) continue;
        if (!gather_inputs(instance, tick)) {
          stop_now = true;
          result.stopped_by = "request";
          break;
        }
        for (auto& output : instance.outputs)
          output.declaration.port->begin_tick(tick, info_base.time);
        Tick info = info_base;
        info.period = instance.context.period();
        if (options_.update_observer) options_.update_observer(instance.config->name, true);
        const std::int64_t t0 = clock_->now_ns();
        const UpdateStatus status = instance.handle->update(info);
        const std::int64_t t1 = clock_->now_ns();
        if (options_.update_observer) options_.update_observer(instance.config->name, false);
        {
          std::lock_guard<std::mutex> lock(stats_mutex_);
          instance.update_time.add(t1 - t0);
          ++instance.updates;
          if (status == UpdateStatus::error) ++instance.errors;
        }
        publish_outputs(instance);
        if (status == UpdateStatus::error) {
          std::lock_guard<std::mutex> lock(stats_mutex_);
          instance.state = LifecycleState::error;
          instance.message = instance.handle->message();
          notice("component '" + instance.config->name + "' failed at tick " +
                 std::to_string(tick) + ": " + instance.message);
          if (!realtime)
            throw std::runtime_error("component '" + instance.config->name +
                                     "' failed at tick " + std::to_string(tick) + ": " +
                                     instance.message);
        } else if (status == UpdateStatus::stop_run) {
          stop_now = true;
          result.stopped_by = "component " + instance.config->name;
          result.verdict = instance.handle->message();
          broadcast_stop(tick + 1);
        }
      }
      if (recorder_) recorder_->check();   // a write error or a full disk stops the run
      if (stop_now) {
        ++tick;
        break;
      }
      if (realtime) {
        deadline_ns += period_ns;
        const std::int64_t now = clock_->now_ns();
        if (now > deadline_ns) {
          // Overrun: skip the deadlines already missed instead of bursting to catch up.
          const std::int64_t missed = (now - deadline_ns) / period_ns + 1;
          ++result.overruns;
          overruns_ = result.overruns;
          result.missed_deadlines += static_cast<std::uint64_t>(missed);
          deadline_ns += missed * period_ns;
        }
      }
    }
  } catch (const std::exception& error) {
    fail(result, error.what());
  }
  result.ticks = tick - start_tick;
  next_tick_ = tick;
  tick_ = tick;
  running_ = false;
  swap_done_.notify_all();
  publish_status();
  if (recorder_ && !recorder_->finished()) {
    // The file is complete (summary, footer) when run() returns; a later run() of the same
    // executor is not recorded.
    try {
      recorder_->finish();
      notice("recorded " + std::to_string(recorder_->messages()) + " samples, " +
             std::to_string(recorder_->bytes_written()) + " bytes, to " + recorder_->path() +
             (recorder_->ring_waits() ? " (the loop waited for the writer " +
                                            std::to_string(recorder_->ring_waits()) + " times)"
                                      : ""));
    } catch (const std::exception& error) {
      fail(result, error.what());
    }
  }
  return result;
}

}  // namespace foothold::runtime
