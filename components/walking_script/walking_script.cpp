// walking_script: publishes walking_command from a time schedule, for lockstep runs where no
// human drives `foothold walk`.
//
// Ports:       walking_command (out, WalkingCommand), published at the first update and
//              whenever the active segment changes (the pattern generator reads it with
//              fresh(), so a changed command must be a new sample; an unchanged one need not be
//              repeated).
// Parameters:  schedule  "t vx vy wz; t vx vy wz; ..." (start time s, forward m/s, lateral
//                        m/s, yaw rate rad/s); a segment holds until the next one; before the
//                        first segment and in an all-zero segment, walk = false (stand).
//              stop_at   s; from then on walk = false (0: never).
#include <stdexcept>

#include "foothold/plugin.hpp"
#include "walking_script_schedule.hpp"

namespace foothold::components {

class WalkingScript final : public Component {
 public:
  void declare(Declarations& d) override {
    d.output(command_out_, "walking_command");
    d.parameter("schedule", schedule_text_, "",
                "segments \"t vx vy wz; ...\": start time s, forward m/s, lateral m/s, yaw "
                "rate rad/s; each holds until the next; all zeros: stand");
    d.parameter("stop_at", stop_at_, 0.0, "stand from this time on, s (0: never)", {0.0, 1e9});
  }

  void configure(const ConfigureContext&) override {
    schedule_ = walking_script::Schedule::parse(schedule_text_, stop_at_, "schedule");
  }

  void activate() override { published_once_ = false; }

  UpdateStatus update(const Tick& tick) noexcept override {
    const std::ptrdiff_t segment = schedule_.segment_at(tick.time);
    if (published_once_ && segment == published_segment_) return UpdateStatus::ok;
    const walking_script::Command command = schedule_.command_at(tick.time);
    msg::WalkingCommand& out = command_out_.sample();
    out.forward_velocity(command.forward);
    out.lateral_velocity(command.lateral);
    out.yaw_rate(command.yaw_rate);
    out.walk(command.walk);
    command_out_.publish();
    published_segment_ = segment;
    published_once_ = true;
    return UpdateStatus::ok;
  }

 private:
  OutputPort<msg::WalkingCommand> command_out_;
  std::string schedule_text_;
  double stop_at_ = 0.0;
  walking_script::Schedule schedule_;
  std::ptrdiff_t published_segment_ = walking_script::Schedule::kNone;
  bool published_once_ = false;
};

}  // namespace foothold::components

FOOTHOLD_PLUGIN(foothold::components::WalkingScript, "walking_script",
                "walking_command from a time schedule \"t vx vy wz; ...\" (lockstep runs)")
