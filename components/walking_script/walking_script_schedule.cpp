#include "walking_script_schedule.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace foothold::walking_script {

namespace {

std::string trimmed(const std::string& s) {
  const auto first = s.find_first_not_of(" \t\r\n");
  if (first == std::string::npos) return "";
  return s.substr(first, s.find_last_not_of(" \t\r\n") - first + 1);
}

std::vector<std::string> words_of(const std::string& s) {
  std::vector<std::string> words;
  std::stringstream in(s);
  for (std::string word; in >> word;) words.push_back(word);
  return words;
}

// std::from_chars: locale-independent and it must consume the whole word ("0.2x" fails).
bool parse_number(const std::string& word, double& value) {
  const char* end = word.data() + word.size();
  const auto [stop, error] = std::from_chars(word.data(), end, value);
  return error == std::errc() && stop == end;
}

}  // namespace

Schedule Schedule::parse(const std::string& text, double stop_at, const std::string& parameter) {
  if (!std::isfinite(stop_at) || stop_at < 0.0)
    throw std::invalid_argument("parameter 'stop_at' must be a finite time >= 0 s (0: never)");
  if (trimmed(text).empty())
    throw std::invalid_argument("parameter '" + parameter +
                                "' is empty; expected segments \"t vx vy wz; t vx vy wz; ...\"");
  std::vector<std::string> pieces;
  std::stringstream in(text);
  for (std::string piece; std::getline(in, piece, ';');) pieces.push_back(trimmed(piece));
  if (pieces.size() > 1 && pieces.back().empty()) pieces.pop_back();  // "...; t vx vy wz;"

  static const char* const kNames[4] = {"start time", "forward velocity", "lateral velocity",
                                        "yaw rate"};
  Schedule schedule;
  schedule.stop_at_ = stop_at;
  for (std::size_t k = 0; k < pieces.size(); ++k) {
    const std::string where = "parameter '" + parameter + "': segment " + std::to_string(k + 1) +
                              " (\"" + pieces[k] + "\"): ";
    const std::vector<std::string> words = words_of(pieces[k]);
    if (words.size() != 4)
      throw std::invalid_argument(where + std::to_string(words.size()) +
                                  " values; expected 4: t vx vy wz (s, m/s, m/s, rad/s)");
    double values[4];
    for (std::size_t i = 0; i < 4; ++i) {
      if (!parse_number(words[i], values[i]))
        throw std::invalid_argument(where + kNames[i] + " '" + words[i] + "' is not a number");
      if (!std::isfinite(values[i]))
        throw std::invalid_argument(where + kNames[i] + " is " + words[i] +
                                    "; expected a finite number");
    }
    if (values[0] < 0.0)
      throw std::invalid_argument(where + "start time " + words[0] + " s is negative");
    if (k > 0 && !(values[0] > schedule.segments_.back().start_time))
      throw std::invalid_argument(where + "start time " + words[0] +
                                  " s does not come after the previous segment's (" +
                                  words_of(pieces[k - 1]).front() +
                                  " s); start times must increase");
    schedule.segments_.push_back(Segment{values[0], values[1], values[2], values[3]});
  }
  return schedule;
}

std::ptrdiff_t Schedule::segment_at(double t) const {
  if (stop_at_ > 0.0 && t >= stop_at_ - kTimeTolerance) return kNone;
  // The last segment whose start time is <= t.
  const auto after = std::upper_bound(
      segments_.begin(), segments_.end(), t + kTimeTolerance,
      [](double time, const Segment& segment) { return time < segment.start_time; });
  return after == segments_.begin() ? kNone : (after - segments_.begin()) - 1;
}

Command Schedule::command_at(double t) const {
  const std::ptrdiff_t k = segment_at(t);
  if (k == kNone) return Command{};
  const Segment& s = segments_[static_cast<std::size_t>(k)];
  return Command{s.forward, s.lateral, s.yaw_rate, !s.stands()};
}

}  // namespace foothold::walking_script
