// `foothold record info|diff` and `foothold view`: recordings (MCAP) read back.
#include "record_commands.hpp"

#include <dirent.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "foothold/model/robot_model.hpp"
#include "foothold/runtime/mcap.hpp"
#include "foothold/runtime/recording.hpp"
#include "foothold/sim/scene.hpp"

namespace foothold::tools {
namespace mcap = runtime::mcap;
namespace {

bool is_directory(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode);
}

/// A recording is a file, or a folder of them (one per process, as `launch --record-dir`).
std::vector<std::string> recording_files(const std::string& path) {
  if (!is_directory(path)) return {path};
  std::vector<std::string> files;
  if (DIR* dir = ::opendir(path.c_str())) {
    while (dirent* entry = ::readdir(dir)) {
      const std::string name = entry->d_name;
      if (name.size() > 5 && name.compare(name.size() - 5, 5, ".mcap") == 0)
        files.push_back(path + "/" + name);
    }
    ::closedir(dir);
  }
  std::sort(files.begin(), files.end());
  if (files.empty()) throw std::runtime_error(path + ": a folder with no .mcap file");
  return files;
}

double period_of(const mcap::Reader& reader) {
  if (const auto* m = reader.find_metadata(runtime::kDeploymentMetadata)) {
    auto it = m->entries.find("period");
    if (it != m->entries.end()) {
      const double period = std::strtod(it->second.c_str(), nullptr);
      if (period > 0) return period;
    }
  }
  return 0.0;
}

std::uint64_t tick_of(std::uint64_t log_time, double period) {
  return period > 0 ? static_cast<std::uint64_t>(static_cast<double>(log_time) / (period * 1e9) + 0.5)
                    : log_time;
}

std::string human_bytes(double bytes) {
  char text[32];
  if (bytes >= 1e6) std::snprintf(text, sizeof text, "%.1f MB", bytes / 1e6);
  else if (bytes >= 1e3) std::snprintf(text, sizeof text, "%.1f kB", bytes / 1e3);
  else std::snprintf(text, sizeof text, "%.0f B", bytes);
  return text;
}

int record_info(const std::vector<std::string>& args) {
  if (args.size() != 1) throw std::invalid_argument("record info needs one FILE.mcap");
  const mcap::Reader reader(args[0]);
  const auto& stats = reader.statistics();
  const double duration = static_cast<double>(stats.message_end_time - stats.message_start_time) * 1e-9;
  std::printf("%s: %s, %s (library '%s')\n", reader.path().c_str(),
              human_bytes(static_cast<double>(reader.file_size())).c_str(),
              reader.recovered() ? "INCOMPLETE (no summary: read up to its last complete chunk)"
                                 : "complete",
              reader.library().c_str());
  if (reader.recovered()) std::printf("  recovery: %s\n", reader.recovery_note().c_str());
  if (const auto* m = reader.find_metadata(runtime::kDeploymentMetadata)) {
    std::printf("  deployment:");
    for (const auto& [key, value] : m->entries)
      if (!value.empty()) std::printf(" %s=%s", key.c_str(), value.c_str());
    std::printf("\n");
  }
  std::printf("  messages: %llu in %u chunks, %.3f s to %.3f s (%.3f s)\n",
              static_cast<unsigned long long>(stats.message_count), stats.chunk_count,
              static_cast<double>(stats.message_start_time) * 1e-9,
              static_cast<double>(stats.message_end_time) * 1e-9, duration);
  std::printf("  %-4s %-24s %-34s %10s %10s\n", "id", "topic", "type", "messages", "rate Hz");
  for (const auto& [id, channel] : reader.channels()) {
    auto schema = reader.schemas().find(channel.schema_id);
    auto count = stats.channel_message_counts.find(id);
    const std::uint64_t n = count == stats.channel_message_counts.end() ? 0 : count->second;
    std::printf("  %-4u %-24s %-34s %10llu %10.1f\n", id, channel.topic.c_str(),
                schema == reader.schemas().end() ? "?" : schema->second.name.c_str(),
                static_cast<unsigned long long>(n), duration > 0 && n > 1 ? static_cast<double>(n - 1) / duration : 0.0);
  }
  for (const auto& a : reader.attachments())
    std::printf("  attachment %s (%s, %s)\n", a.name.c_str(), a.media_type.c_str(),
                human_bytes(static_cast<double>(a.data.size())).c_str());
  return 0;
}

struct SampleKey {
  std::uint64_t tick;
  std::string topic;
  std::uint64_t hash;
  std::uint64_t size;
};

std::uint64_t fnv1a(const std::uint8_t* data, std::size_t size) {
  std::uint64_t h = 1469598103934665603ull;
  for (std::size_t i = 0; i < size; ++i) h = (h ^ data[i]) * 1099511628211ull;
  return h;
}

/// The samples of a recording sorted by (tick, topic). For an incomplete recording (a killed
/// run), `*complete_before` is its last tick: that tick may be cut, the ticks before are whole.
std::vector<SampleKey> sample_keys(const std::string& path, const std::set<std::string>& ignored,
                                   std::uint64_t* complete_before) {
  std::vector<SampleKey> keys;
  *complete_before = ~0ull;
  for (const auto& file : recording_files(path)) {
    const mcap::Reader reader(file);
    if (reader.recovered())
      std::fprintf(stderr, "notice: %s is incomplete (%s): compared up to its last chunk\n",
                   file.c_str(), reader.recovery_note().c_str());
    const double period = period_of(reader);
    if (reader.recovered())
      *complete_before = std::min(*complete_before,
                                  tick_of(reader.statistics().message_end_time, period));
    reader.for_each_message([&](const mcap::MessageView& m) {
      const mcap::ChannelInfo& channel = reader.channels().at(m.channel_id);
      const std::string& topic = channel.topic;
      if (ignored.count(topic) || channel.metadata.count(runtime::kDerivedChannel)) return;
      keys.push_back({tick_of(m.log_time, period), topic, fnv1a(m.data, m.size), m.size});
    });
  }
  std::stable_sort(keys.begin(), keys.end(), [](const SampleKey& a, const SampleKey& b) {
    return a.tick != b.tick ? a.tick < b.tick : a.topic < b.topic;
  });
  return keys;
}

int record_diff(const std::vector<std::string>& words) {
  std::vector<std::string> args;
  std::set<std::string> ignored;
  for (std::size_t i = 0; i < words.size(); ++i) {
    if (words[i] == "--ignore") {
      if (i + 1 >= words.size()) throw std::invalid_argument("--ignore needs TOPIC[,TOPIC...]");
      std::stringstream list(words[++i]);
      for (std::string topic; std::getline(list, topic, ',');) ignored.insert(topic);
    } else if (words[i].rfind("--", 0) == 0) {
      throw std::invalid_argument("record diff: unknown option " + words[i]);
    } else {
      args.push_back(words[i]);
    }
  }
  if (args.size() != 2) throw std::invalid_argument("record diff needs two recordings (files or folders)");
  std::uint64_t a_whole = 0, b_whole = 0;
  auto a = sample_keys(args[0], ignored, &a_whole);
  auto b = sample_keys(args[1], ignored, &b_whole);
  // An incomplete recording is compared up to its last whole tick.
  const std::uint64_t whole = std::min(a_whole, b_whole);
  auto cut = [whole](std::vector<SampleKey>& keys) {
    keys.erase(std::find_if(keys.begin(), keys.end(), [whole](const SampleKey& k) { return k.tick >= whole; }),
               keys.end());
  };
  if (whole != ~0ull) {
    cut(a);
    cut(b);
  }
  const std::size_t n = std::min(a.size(), b.size());
  for (std::size_t i = 0; i < n; ++i) {
    const SampleKey& x = a[i];
    const SampleKey& y = b[i];
    if (x.tick != y.tick || x.topic != y.topic) {
      const SampleKey& first = (x.tick < y.tick || (x.tick == y.tick && x.topic < y.topic)) ? x : y;
      std::printf("differ: topic '%s' tick %llu is only in %s\n", first.topic.c_str(),
                  static_cast<unsigned long long>(first.tick),
                  (&first == &x ? args[0] : args[1]).c_str());
      return 1;
    }
    if (x.hash != y.hash || x.size != y.size) {
      std::printf("differ: topic '%s' tick %llu: the samples differ (%llu and %llu bytes)\n",
                  x.topic.c_str(), static_cast<unsigned long long>(x.tick),
                  static_cast<unsigned long long>(x.size), static_cast<unsigned long long>(y.size));
      return 1;
    }
  }
  if (a.size() != b.size()) {
    const SampleKey& extra = a.size() > b.size() ? a[n] : b[n];
    std::printf("differ: topic '%s' tick %llu is only in %s (the other ends before)\n",
                extra.topic.c_str(), static_cast<unsigned long long>(extra.tick),
                (a.size() > b.size() ? args[0] : args[1]).c_str());
    return 1;
  }
  std::set<std::string> topics;
  for (const auto& k : a) topics.insert(k.topic);
  if (whole != ~0ull) {
    std::printf("identical up to tick %llu: %zu samples on %zu topics; %s is incomplete and "
                "ends there\n", static_cast<unsigned long long>(whole), a.size(), topics.size(),
                (a_whole == whole ? args[0] : args[1]).c_str());
    return 1;
  }
  std::printf("identical: %zu samples on %zu topics, ticks %llu to %llu\n", a.size(), topics.size(),
              static_cast<unsigned long long>(a.empty() ? 0 : a.front().tick),
              static_cast<unsigned long long>(a.empty() ? 0 : a.back().tick));
  return 0;
}

// ------------------------------------------------------------------------------------------
// view

std::string json_string(const std::string& s) {
  std::string out = "\"";
  for (const char c : s) {
    if (c == '"' || c == '\\') { out += '\\'; out += c; }
    else if (static_cast<unsigned char>(c) < 0x20) { char b[8]; std::snprintf(b, sizeof b, "\\u%04x", c); out += b; }
    else out += c;
  }
  return out + "\"";
}

std::string base64(const std::string& data) {
  static const char* table = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((data.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < data.size(); i += 3) {
    const std::uint32_t v = (static_cast<std::uint8_t>(data[i]) << 16) |
                            (static_cast<std::uint8_t>(data[i + 1]) << 8) | static_cast<std::uint8_t>(data[i + 2]);
    out += table[v >> 18]; out += table[(v >> 12) & 63]; out += table[(v >> 6) & 63]; out += table[v & 63];
  }
  if (i < data.size()) {
    std::uint32_t v = static_cast<std::uint8_t>(data[i]) << 16;
    if (i + 1 < data.size()) v |= static_cast<std::uint8_t>(data[i + 1]) << 8;
    out += table[v >> 18]; out += table[(v >> 12) & 63];
    out += i + 1 < data.size() ? table[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

std::string read_whole(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read '" + path + "'");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string self_directory() {
  char buffer[4096];
  const ssize_t n = ::readlink("/proc/self/exe", buffer, sizeof buffer - 1);
  if (n <= 0) return ".";
  std::string path(buffer, static_cast<std::size_t>(n));
  return path.substr(0, path.rfind('/'));
}

std::string viewer_template_path() {
  if (const char* env = std::getenv("FOOTHOLD_VIEWER_TEMPLATE")) return env;
  return self_directory() + "/../share/foothold/viewer_template.html";
}

/// The attachment holding the robot: the one a `robot`/`urdf` parameter names, else the first
/// whose text is a URDF.
const mcap::Attachment* robot_attachment(const mcap::Reader& reader) {
  // A URDF's root is <robot ...>; a robot description's (<robot_description>) is not one: the
  // recording attaches the URDF it names under "COMPONENT.robot.urdf".
  auto is_urdf = [](const mcap::Attachment& a) {
    for (auto at = a.data.find("<robot"); at != std::string::npos; at = a.data.find("<robot", at + 1)) {
      const char next = at + 6 < a.data.size() ? a.data[at + 6] : '\0';
      if (next == ' ' || next == '>' || next == '\n' || next == '\t') return true;
    }
    return false;
  };
  if (const auto* files = reader.find_metadata(runtime::kFilesMetadata))
    for (const auto& [parameter, name] : files->entries) {
      const std::string p = parameter.substr(parameter.rfind('.') + 1);
      if (p == "robot" || p == "urdf")
        if (const auto* a = reader.find_attachment(name); a && is_urdf(*a)) return a;
    }
  for (const auto& a : reader.attachments())
    if (is_urdf(a)) return &a;
  return nullptr;
}

const mcap::Attachment* scene_attachment(const mcap::Reader& reader) {
  if (const auto* files = reader.find_metadata(runtime::kFilesMetadata))
    for (const auto& [parameter, name] : files->entries)
      if (parameter.substr(parameter.rfind('.') + 1) == "scene")
        if (const auto* a = reader.find_attachment(name)) return a;
  return nullptr;
}

std::string terrain_json(const sim::Scene& scene) {
  std::ostringstream out;
  out.precision(9);
  out << "[";
  bool first = true;
  auto box = [&](const Eigen::Vector3d& c, const Eigen::Vector3d& s, const Eigen::Quaterniond& q) {
    out << (first ? "" : ",") << "{\"center\":[" << c.x() << "," << c.y() << "," << c.z()
        << "],\"size\":[" << s.x() << "," << s.y() << "," << s.z() << "],\"quaternion\":["
        << q.w() << "," << q.x() << "," << q.y() << "," << q.z() << "]}";
    first = false;
  };
  for (const auto& b : scene.boxes) box(b.position, b.size, b.orientation);
  out << "]";
  return out.str();
}

const char* const kViewerTypes[] = {"foothold::msg::RobotState", "foothold::msg::WalkingStatus",
                                    "foothold::msg::WalkingReference", "foothold::msg::ContactSet"};

int view(const std::vector<std::string>& args, const std::string& output_option, int every) {
  if (args.size() != 1) throw std::invalid_argument("view needs one FILE.mcap");
  if (every < 1) throw std::invalid_argument("--every: expected a whole number >= 1");
  const std::string input = args[0];
  std::string output = output_option;
  if (output.empty()) {
    const auto dot = input.rfind(".mcap");
    output = (dot == std::string::npos ? input : input.substr(0, dot)) + ".html";
  }
  const mcap::Reader reader(input);
  const std::string template_path = viewer_template_path();
  const std::string page = [&] {
    std::ifstream probe(template_path);
    if (!probe)
      throw std::runtime_error("the replay page template '" + template_path +
                               "' is missing: it is built with the project when Node.js and npm "
                               "are installed (set FOOTHOLD_VIEWER_TEMPLATE to use another)");
    return read_whole(template_path);
  }();
  const std::string placeholder = std::string("@@FOOTHOLD_RECORDING") + "_BASE64@@";
  const auto at = page.find(placeholder);
  if (at == std::string::npos)
    throw std::runtime_error(template_path + ": no recording placeholder in the page template");

  const auto* robot = robot_attachment(reader);
  if (!robot) throw std::runtime_error(input + ": the recording holds no robot description (URDF attachment)");
  const model::RobotModel model = model::RobotModel::from_urdf_string(robot->data, input + ":" + robot->name);
  std::string joints = "[";
  for (const auto& joint : model.joints()) joints += (joints.size() > 1 ? "," : "") + json_string(joint.name);
  joints += "]";
  std::string terrain = "[]";
  std::optional<std::string> ground_height;
  if (const auto* scene_file = scene_attachment(reader)) {
    const sim::Scene scene = sim::parse_scene(scene_file->data, input + ":" + scene_file->name);
    terrain = terrain_json(scene);
    if (scene.has_ground) ground_height = std::to_string(scene.ground_height);
  }

  // The page's own recording: the channels it draws, every `every`-th tick, and the robot.
  char temp_name[] = "/tmp/foothold_view_XXXXXX";
  const int fd = ::mkstemp(temp_name);
  if (fd < 0) throw std::runtime_error("cannot create a temporary file in /tmp");
  ::close(fd);
  std::string slim;
  try {
    mcap::Writer writer(temp_name, mcap::Writer::Options{});
    std::map<std::uint16_t, std::uint16_t> channel_map;   // input id -> output id
    std::map<std::uint16_t, std::uint16_t> schema_map;
    for (const auto& [id, channel] : reader.channels()) {
      auto schema = reader.schemas().find(channel.schema_id);
      if (schema == reader.schemas().end()) continue;
      if (std::find(std::begin(kViewerTypes), std::end(kViewerTypes), schema->second.name) == std::end(kViewerTypes))
        continue;
      if (!schema_map.count(schema->first))
        schema_map[schema->first] = writer.add_schema(schema->second.name, schema->second.encoding, schema->second.data);
      channel_map[id] = writer.add_channel(schema_map[schema->first], channel.topic, channel.message_encoding);
    }
    if (channel_map.empty()) throw std::runtime_error(input + ": no channel the page can draw (robot_state, ...)");
    writer.add_attachment({0, 0, robot->name, "application/xml", robot->data});
    for (const auto& a : reader.attachments())   // the robot's meshes, found when recording
      if (a.media_type.rfind("model/", 0) == 0) writer.add_attachment(a);
    std::string title = input.substr(input.rfind('/') + 1);
    if (const auto* d = reader.find_metadata(runtime::kDeploymentMetadata)) {
      writer.add_metadata(*d);
      auto name = d->entries.find("name");
      if (name != d->entries.end() && !name->second.empty()) title = name->second;
    }
    std::map<std::string, std::string> viewer{
        {"joint_names", joints}, {"terrain", terrain}, {"urdf", robot->name}, {"title", title}};
    if (ground_height) viewer["ground_height"] = *ground_height;
    writer.add_metadata({"foothold.viewer", viewer});
    const double period = period_of(reader);
    // A live line on a terminal: a long recording takes a while to pack.
    const bool progress = isatty(STDERR_FILENO) != 0;
    const double end = static_cast<double>(reader.statistics().message_end_time) * 1e-9;
    auto last = std::chrono::steady_clock::now();
    reader.for_each_message([&](const mcap::MessageView& m) {
      if (progress && std::chrono::steady_clock::now() - last > std::chrono::milliseconds(500)) {
        last = std::chrono::steady_clock::now();
        std::fprintf(stderr, "\r\033[K  view: %.1f / %.1f s of the recording", static_cast<double>(m.log_time) * 1e-9, end);
      }
      auto out = channel_map.find(m.channel_id);
      if (out == channel_map.end()) return;
      if (tick_of(m.log_time, period) % static_cast<std::uint64_t>(every) != 0) return;
      writer.write_message(out->second, m.sequence, m.log_time, m.publish_time, m.data, m.size);
    });
    writer.close();
    if (progress) std::fprintf(stderr, "\r\033[K");
    slim = read_whole(temp_name);
  } catch (...) {
    ::unlink(temp_name);
    throw;
  }
  ::unlink(temp_name);
  std::ofstream out(output, std::ios::binary | std::ios::trunc);
  if (!out) throw std::runtime_error("cannot write '" + output + "'");
  out << page.substr(0, at) << base64(slim) << page.substr(at + placeholder.size());
  out.close();
  if (!out) throw std::runtime_error("write to '" + output + "' failed");
  std::printf("%s: replay page of %s (%s of recording inside)\n", output.c_str(), input.c_str(),
              human_bytes(static_cast<double>(slim.size())).c_str());
  return 0;
}

}  // namespace

int command_record(const std::vector<std::string>& words) {
  if (words.empty() || words[0] == "--help" || words[0] == "help") {
    std::puts("usage: foothold record info FILE.mcap\n"
              "       foothold record diff [--ignore TOPIC,...] A B\n"
              "                                    (A, B: a recording, or a folder of them)\n"
              "  info: channels, message counts, rates, duration, attachments\n"
              "  diff: the first topic and tick where two recordings differ (exit 1), or\n"
              "        'identical' (exit 0), exit 2 if one cannot be read; a folder is the\n"
              "        union of its .mcap files; derived channels (tf, scene) are not\n"
              "        compared; --ignore leaves topics out (hqp_solution\n"
              "        carries the solver's wall time, which differs from run to run)");
    return words.empty() ? 2 : 0;
  }
  const std::vector<std::string> rest(words.begin() + 1, words.end());
  if (words[0] == "info") return record_info(rest);
  if (words[0] == "diff") {
    // Exit 1 means "they differ": an unreadable recording is another outcome (2).
    try {
      return record_diff(rest);
    } catch (const std::exception& error) {
      std::fprintf(stderr, "foothold record diff: %s\n", error.what());
      return 2;
    }
  }
  throw std::invalid_argument("record: unknown subcommand '" + words[0] + "' (info, diff)");
}

int command_view(const std::vector<std::string>& positional, const std::string& output, int every) {
  return view(positional, output, every);
}

}  // namespace foothold::tools
