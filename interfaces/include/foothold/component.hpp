// The component contract (see README "Writing a component").
//
// Lifecycle, as in OROCOS and ros2_control:
//   declare    ports and parameters, on a fresh instance (no side effects);
//   configure  parameters are set and validated; allocate everything here; may throw;
//   activate   about to be updated; may throw;
//   update     once every `divisor` base ticks; returns a status; never throws, never
//              allocates, never blocks (the executor waits for lockstep inputs before it);
//   deactivate / cleanup   the reverse of activate / configure; may throw.
// An exception from a non-real-time hook is caught by the executor and puts the component
// into the error state with the exception's message kept.
#pragma once

#include <cstdarg>
#include <cstdint>
#include <string>
#include <vector>

#include "foothold/parameters.hpp"
#include "foothold/ports.hpp"

namespace foothold {

enum class UpdateStatus {
  ok,
  warning,  ///< the update did its job but something is worth reporting (see message())
  error,    ///< the component cannot go on; the executor moves it to the error state
  stop_run  ///< the run is over (e.g. a fall verdict, in message()); the executor stops
};

enum class LifecycleState { unconfigured, inactive, active, error, finalized };
const char* to_string(LifecycleState state);

/// What one `update()` call is about.
struct Tick {
  std::uint64_t index = 0;    ///< base tick of this update (0-based)
  double time = 0.0;          ///< simulated time, s (index * base_period)
  double period = 0.0;        ///< this component's period, s (divisor * base_period)
};

enum class RunMode { realtime, lockstep };

/// What `configure()` may ask of the deployment around it.
struct ConfigureContext {
  std::string component_name;
  std::string process_name;
  double base_period = 0.001;   ///< s
  int divisor = 1;              ///< the component runs every `divisor` base ticks
  RunMode mode = RunMode::lockstep;
  std::string root_directory;   ///< relative paths in parameters resolve against it

  double period() const { return base_period * divisor; }
  /// `path` if absolute, else root_directory/path.
  std::string resolve_path(const std::string& path) const;
};

struct PortDeclaration {
  std::string name;             ///< default topic name (the deployment may remap it)
  std::string type_name;        ///< DDS type name, e.g. "foothold::msg::RobotState"
  bool is_input = true;
  InputOptions options;         ///< inputs only
  PortBase* port = nullptr;
};

/// Collects what a component declares. Declaring the same name twice throws.
class Declarations {
 public:
  template <class T>
  void input(InputPort<T>& port, const std::string& name, InputOptions options = {}) {
    add_port({name, MessageTraits<T>::type_name, true, options, &port});
  }
  template <class T>
  void output(OutputPort<T>& port, const std::string& name) {
    add_port({name, MessageTraits<T>::type_name, false, {}, &port});
  }

  void parameter(const std::string& name, double& value, double default_value,
                 const std::string& description, Range range = {});
  void parameter(const std::string& name, std::int64_t& value, std::int64_t default_value,
                 const std::string& description, Range range = {});
  void parameter(const std::string& name, bool& value, bool default_value,
                 const std::string& description);
  void parameter(const std::string& name, std::string& value, const std::string& default_value,
                 const std::string& description, std::vector<std::string> choices = {});
  void parameter(const std::string& name, std::vector<double>& value,
                 const std::vector<double>& default_value, const std::string& description,
                 Range range = {}, std::size_t list_size = 0);

  const std::vector<PortDeclaration>& ports() const { return ports_; }
  const std::vector<ParameterSpec>& parameters() const { return parameters_; }
  const ParameterSpec* find_parameter(const std::string& name) const;

 private:
  void add_port(PortDeclaration declaration);
  void add_parameter(ParameterSpec spec);
  std::vector<PortDeclaration> ports_;
  std::vector<ParameterSpec> parameters_;
};

/// Opaque state handed from a component to its replacement at a runtime swap. The format is
/// the components' business (they should tag and version it); empty means "no state".
using SavedState = std::vector<std::uint8_t>;

class Component {
 public:
  virtual ~Component() = default;

  virtual void declare(Declarations& declarations) = 0;
  virtual void configure(const ConfigureContext& /*context*/) {}
  virtual void activate() {}
  virtual UpdateStatus update(const Tick& tick) noexcept = 0;
  virtual void deactivate() {}
  virtual void cleanup() {}

  /// Swap support. `save_state` fills `state` and returns true when the component can hand
  /// its state over; `restore_state` returns false when it does not understand `state` (and
  /// then starts fresh) and throws when the state is understood but invalid.
  virtual bool save_state(SavedState& /*state*/) const { return false; }
  virtual bool restore_state(const SavedState& /*state*/) { return false; }

  /// The last message the component reported (warnings and errors), "" if none.
  const char* message() const { return message_; }
  void clear_message() { message_[0] = '\0'; }

 protected:
  /// printf-style report into a fixed buffer: safe to call from `update()` (no allocation).
  void report(const char* format, ...) noexcept __attribute__((format(printf, 2, 3)));

 private:
  char message_[256] = {};
};

}  // namespace foothold
