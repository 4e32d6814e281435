// A small MCAP recording for the tests (recording tests, fuzz tests): two channels, an
// attachment, metadata and `n` messages in small chunks.
#pragma once

#include <algorithm>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "foothold/runtime/mcap.hpp"

namespace foothold::test {

using runtime::mcap::Compression;
using runtime::mcap::Writer;

struct Written {
  std::uint16_t channel;
  std::uint64_t time;
  std::string data;
};

inline std::vector<Written> write_sample(const std::string& path, Compression compression, int n,
                                         std::size_t chunk_size = 2000, bool crc = true) {
  Writer::Options options;
  options.compression = compression;
  options.chunk_size = chunk_size;
  options.crc = crc;
  Writer writer(path, options);
  const auto schema = writer.add_schema("foothold::msg::RobotState", "omgidl", "struct RobotState {};");
  const auto a = writer.add_channel(schema, "robot_state", "cdr", {{"k", "v"}});
  const auto b = writer.add_channel(schema, "other", "cdr");
  writer.add_attachment({1, 2, "robot.urdf", "application/xml", "<robot name=\"r\"/>"});
  writer.add_metadata({"foothold.deployment", {{"period", "0.001"}, {"name", "test"}}});
  std::vector<Written> written;
  std::mt19937 random(7);
  for (int i = 0; i < n; ++i) {
    std::string data(static_cast<std::size_t>(20 + random() % 200), '\0');
    // Runs of 8 equal 2-bit symbols: compressible, not constant.
    for (std::size_t k = 0; k < data.size(); k += 8) {
      const char symbol = static_cast<char>(random() % 4);
      for (std::size_t j = k; j < std::min(k + 8, data.size()); ++j) data[j] = symbol;
    }
    const std::uint16_t channel = i % 3 == 0 ? b : a;
    const std::uint64_t time = static_cast<std::uint64_t>(i) * 1000000u;
    writer.write_message(channel, static_cast<std::uint32_t>(i), time, time,
                         reinterpret_cast<const std::uint8_t*>(data.data()), data.size());
    written.push_back({channel, time, data});
  }
  writer.close();
  return written;
}

}  // namespace foothold::test
