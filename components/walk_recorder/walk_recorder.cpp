// walk_recorder: records a walking run tick by tick and, at the end of the run, prints a
// summary and writes the CSV and the figures 6, 7 and 8 of Ramos et al. 2012
// (core: include/foothold/recorder/walk_log.hpp).
//
// Ports:       walking_status (in, WalkingStatus, synchronous: the task stack's every tick);
//              walking_reference (in, WalkingReference, asynchronous, optional: the reference
//              ZMP column of the CSV).
// Parameters:  output         path prefix (relative: to the deployment root): <output>.csv,
//                             <output>_com.png, <output>_right_foot.png,
//                             <output>_left_foot.png, <output>_summary.txt; empty: only print
//                             the summary. Its folder is checked at configure time.
//              duration_hint  s, the run's planned duration: preallocates the log (update()
//                             then never allocates) and tells the summary whether the run
//                             ended early (a fall, an error); 0: unknown, 60 s preallocated.
// The files are written when the executor deactivates the component, which it does when it is
// destroyed at the end of a run (and when the component is swapped out). Write errors are
// printed to stderr, because the executor's destructor keeps no component messages.
#include <cmath>
#include <cstdio>
#include <new>
#include <optional>
#include <stdexcept>
#include <string>

#include "foothold/plugin.hpp"
#include "foothold/recorder/walk_log.hpp"

namespace foothold::components {

namespace {

using recorder::FootMode;
using recorder::FootSample;
using recorder::WalkLog;
using recorder::WalkSample;

constexpr double kDefaultReservedSeconds = 60.0;

FootMode to_mode(msg::FootMode mode) {
  switch (mode) {
    case msg::FOOT_SUPPORT: return FootMode::support;
    case msg::FOOT_SWING: return FootMode::swing;
    case msg::FOOT_LANDING: return FootMode::landing;
  }
  return FootMode::support;
}

FootSample to_sample(const msg::FootStatus& foot) {
  return FootSample{to_mode(foot.mode()), foot.contact_points(), foot.measured().position(),
                    foot.reference().position()};
}

}  // namespace

class WalkRecorder final : public Component {
 public:
  void declare(Declarations& d) override {
    d.input(status_in_, "walking_status");
    d.input(reference_in_, "walking_reference", InputOptions{0, false});
    d.parameter("output", output_, "",
                "path prefix of <output>.csv, _com.png, _right_foot.png, _left_foot.png, "
                "_summary.txt (empty: print the summary only)");
    d.parameter("duration_hint", duration_hint_, 0.0,
                "planned run length, s: preallocation and early-end detection (0: unknown)",
                {0.0, 3600.0});
  }

  void configure(const ConfigureContext& context) override {
    name_ = context.component_name;
    prefix_ = output_.empty() ? "" : context.resolve_path(output_);
    if (!prefix_.empty()) {
      try {
        WalkLog::check_output_prefix(prefix_);
      } catch (const std::exception& e) {
        throw std::invalid_argument("parameter 'output': " + std::string(e.what()));
      }
    }
    log_.emplace(context.period(), duration_hint_);
  }

  void activate() override {
    const double seconds = duration_hint_ > 0.0 ? duration_hint_ : kDefaultReservedSeconds;
    log_->clear();
    log_->reserve(static_cast<std::size_t>(std::ceil(seconds / log_->period())) + 1);
    updates_ = missing_status_ = 0;
    growth_reported_ = false;
    results_pending_ = true;
  }

  UpdateStatus update(const Tick&) noexcept override {
    ++updates_;
    const msg::WalkingStatus* status = status_in_.get();
    if (!status || !status_in_.fresh()) {
      ++missing_status_;
      return UpdateStatus::ok;
    }
    UpdateStatus result = UpdateStatus::ok;
    if (!log_->has_room() && !growth_reported_) {
      report("recording beyond duration_hint (%.1f s): the log grows, update() allocates",
             duration_hint_);
      growth_reported_ = true;
      result = UpdateStatus::warning;
    }
    WalkSample sample;
    sample.time = status->sim_time();
    sample.walking = status->walking();
    sample.com_measured = status->com_measured();
    sample.com_reference = status->com_reference();
    sample.left = to_sample(status->left());
    sample.right = to_sample(status->right());
    sample.steps = status->steps();
    sample.one_point_landings = status->one_point_landings();
    sample.two_point_landings = status->two_point_landings();
    sample.patch_landings = status->patch_landings();
    sample.rejected_contacts = status->rejected_contacts();
    sample.stale_references = status->stale_references();
    const msg::WalkingReference* reference = reference_in_.get();
    if (reference && reference_in_.fresh()) {
      sample.zmp_reference[0] = reference->zmp()[0];
      sample.zmp_reference[1] = reference->zmp()[1];
    }
    try {
      log_->add(sample);
    } catch (const std::bad_alloc&) {
      report("out of memory after %zu samples: recording stopped", log_->samples().size());
      return UpdateStatus::error;
    }
    return result;
  }

  void deactivate() override { write_results(); }
  // Also here: a component in the error state is cleaned up without being deactivated.
  void cleanup() override { write_results(); }

 private:
  void write_results() {
    if (!results_pending_) return;
    results_pending_ = false;
    if (updates_ == 0) return;  // set up and torn down without running (`foothold check`)
    std::string text = recorder::to_text(log_->summary());
    if (missing_status_ > 0)
      text += "  missing status      " + std::to_string(missing_status_) + " of " +
              std::to_string(updates_) + " updates had no fresh walking_status (not recorded)\n";
    std::printf("[%s] %s", name_.c_str(), text.c_str());
    std::fflush(stdout);
    if (prefix_.empty()) return;

    std::string errors;
    const auto attempt = [&errors](auto&& write) {
      try {
        write();
      } catch (const std::exception& e) {
        errors += (errors.empty() ? "" : "; ") + std::string(e.what());
      }
    };
    attempt([&] { log_->write_csv(prefix_ + ".csv"); });
    if (!log_->samples().empty()) attempt([&] { log_->write_figures(prefix_); });
    attempt([&] { recorder::write_text_file(prefix_ + "_summary.txt", text); });
    if (!errors.empty()) {
      std::fprintf(stderr, "[%s] walk_recorder: %s\n", name_.c_str(), errors.c_str());
      throw std::runtime_error(errors);
    }
    std::printf("[%s] wrote %s{.csv,_summary.txt%s}\n", name_.c_str(), prefix_.c_str(),
                log_->samples().empty() ? "" : ",_com.png,_right_foot.png,_left_foot.png");
    std::fflush(stdout);
  }

  InputPort<msg::WalkingStatus> status_in_;
  InputPort<msg::WalkingReference> reference_in_;
  std::string output_, prefix_, name_;
  double duration_hint_ = 0.0;
  std::optional<WalkLog> log_;
  std::uint64_t updates_ = 0, missing_status_ = 0;
  bool growth_reported_ = false;
  bool results_pending_ = false;
};

}  // namespace foothold::components

FOOTHOLD_PLUGIN(foothold::components::WalkRecorder, "walk_recorder",
                "records walking_status; at the end: summary, CSV, CoM and foot figures")
