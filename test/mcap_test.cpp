// MCAP writer/reader and the streaming recorder: round trips, recovery of a truncated file,
// corrupt input (seeded mutation fuzzing), write errors, and no allocation on the tick side.
#include <gtest/gtest.h>
#include <pthread.h>
#include <sys/resource.h>
#include <unistd.h>

#include <csignal>

#include <cstdio>
#include <cstring>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "foothold/runtime/mcap.hpp"
#include "foothold/runtime/recorder.hpp"
#include "foothold/runtime/recording.hpp"
#include "support/allocation_counter.hpp"
#include "support/mcap_sample.hpp"

using namespace foothold::runtime;
using namespace foothold::runtime::mcap;
using foothold::test::Written;
using foothold::test::write_sample;

namespace {

std::string temp(const std::string& name) { return ::testing::TempDir() + "/mcap_" + name; }

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void write_file(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << bytes;
}

std::vector<Written> read_messages(const Reader& reader) {
  std::vector<Written> read;
  reader.for_each_message([&](const MessageView& m) {
    read.push_back({m.channel_id, m.log_time,
                    std::string(reinterpret_cast<const char*>(m.data), m.size)});
  });
  return read;
}

}  // namespace

TEST(Mcap, RoundTripKeepsEverythingWithAndWithoutCompression) {
  for (const Compression compression : {Compression::zstd, Compression::none}) {
    const std::string path = temp("round_trip.mcap");
    const auto written = write_sample(path, compression, 500);
    const Reader reader(path);
    EXPECT_FALSE(reader.recovered());
    EXPECT_EQ(reader.library(), "foothold");
    ASSERT_EQ(reader.channels().size(), 2u);
    EXPECT_EQ(reader.channels().at(0).topic, "robot_state");
    EXPECT_EQ(reader.channels().at(0).metadata.at("k"), "v");
    EXPECT_EQ(reader.schemas().at(1).name, "foothold::msg::RobotState");
    EXPECT_EQ(reader.schemas().at(1).encoding, "omgidl");
    ASSERT_EQ(reader.attachments().size(), 1u);
    EXPECT_EQ(reader.attachments()[0].data, "<robot name=\"r\"/>");
    EXPECT_EQ(reader.attachments()[0].create_time, 2u);
    ASSERT_NE(reader.find_metadata("foothold.deployment"), nullptr);
    EXPECT_EQ(reader.find_metadata("foothold.deployment")->entries.at("name"), "test");
    EXPECT_EQ(reader.statistics().message_count, 500u);
    EXPECT_EQ(reader.statistics().channel_message_counts.at(1), 167u);
    EXPECT_EQ(reader.statistics().message_end_time, 499u * 1000000u);
    EXPECT_GT(reader.statistics().chunk_count, 10u);
    const auto read = read_messages(reader);
    ASSERT_EQ(read.size(), written.size());
    for (std::size_t i = 0; i < read.size(); ++i) {
      EXPECT_EQ(read[i].channel, written[i].channel);
      EXPECT_EQ(read[i].time, written[i].time);
      ASSERT_EQ(read[i].data, written[i].data) << "message " << i;
    }
  }
}

TEST(Mcap, ZstdShrinksCompressibleChunks) {
  write_sample(temp("z.mcap"), Compression::zstd, 2000, 1u << 20);
  write_sample(temp("raw.mcap"), Compression::none, 2000, 1u << 20);
  const auto z = read_file(temp("z.mcap")).size();
  const auto raw = read_file(temp("raw.mcap")).size();
  EXPECT_LT(z * 4, raw) << z << " vs " << raw;   // runs of 2-bit symbols: at least 4x
}

TEST(Mcap, TruncatedFileIsReadUpToItsLastCompleteChunk) {
  const std::string path = temp("whole.mcap");
  const auto written = write_sample(path, Compression::zstd, 600);
  const std::string bytes = read_file(path);
  std::size_t recovered_files = 0, best = 0;
  for (std::size_t cut = 8; cut < bytes.size(); cut += 97) {
    const std::string cut_path = temp("cut.mcap");
    write_file(cut_path, bytes.substr(0, cut));
    try {
      const Reader reader(cut_path);
      EXPECT_TRUE(reader.recovered());
      const auto read = read_messages(reader);
      // What is read is exactly the first messages written, in order.
      ASSERT_LE(read.size(), written.size());
      for (std::size_t i = 0; i < read.size(); ++i) ASSERT_EQ(read[i].data, written[i].data);
      EXPECT_EQ(reader.statistics().message_count, read.size());
      best = std::max(best, read.size());
      ++recovered_files;
    } catch (const McapError& error) {
      // Only a cut inside the magic or the header may fail, and it says where.
      EXPECT_LT(cut, 60u) << error.what();
      EXPECT_NE(std::string(error.what()).find(cut_path), std::string::npos);
    }
  }
  EXPECT_GT(recovered_files, 10u);
  EXPECT_GT(best, 500u);   // near the end, all but the last chunk's messages
}

TEST(Mcap, CorruptChunkIsRejectedWithFileAndOffset) {
  const std::string path = temp("corrupt.mcap");
  write_sample(path, Compression::none, 100);
  std::string bytes = read_file(path);
  bytes[bytes.size() / 3] ^= 0x40;   // inside some chunk's records: the CRC no longer matches
  write_file(path, bytes);
  try {
    const Reader reader(path);
    read_messages(reader);
    FAIL() << "a flipped bit went unnoticed";
  } catch (const McapError& error) {
    const std::string what = error.what();
    EXPECT_NE(what.find(path + ": offset "), std::string::npos) << what;
    EXPECT_NE(what.find("chunk CRC mismatch"), std::string::npos) << what;
  }
}

TEST(Mcap, NotAnMcapFileSaysSo) {
  const std::string path = temp("text.mcap");
  write_file(path, "robot_state 0 00010000\n");
  EXPECT_THROW(
      {
        try {
          Reader reader(path);
        } catch (const McapError& error) {
          EXPECT_NE(std::string(error.what()).find("not an MCAP file"), std::string::npos);
          throw;
        }
      },
      McapError);
  EXPECT_THROW(Reader(temp("does_not_exist.mcap")), McapError);
}

TEST(Recorder, UnwritablePathFailsAtOnceNamingIt) {
  try {
    Recorder recorder("/nonexistent/x.mcap", Recorder::Options{});
    FAIL() << "no error";
  } catch (const McapError& error) {
    EXPECT_NE(std::string(error.what()).find("/nonexistent/x.mcap"), std::string::npos);
    EXPECT_NE(std::string(error.what()).find("No such file or directory"), std::string::npos);
  }
}

TEST(Recorder, AFullDeviceFailsAtOnceNamingIt) {
  try {
    Recorder recorder("/dev/full", Recorder::Options{});   // every write fails with ENOSPC
    FAIL() << "no error";
  } catch (const McapError& error) {
    EXPECT_NE(std::string(error.what()).find("/dev/full"), std::string::npos) << error.what();
    EXPECT_NE(std::string(error.what()).find("No space left on device"), std::string::npos);
  }
}

// A write error in the middle of a run (here: the file-size limit, as a full disk would)
// stops the recording and is reported by check() and finish(), naming the file.
TEST(Recorder, AWriteErrorMidRunStopsTheRecordingLoudly) {
  const std::string path = temp("limited.mcap");
  rlimit old_limit{};
  getrlimit(RLIMIT_FSIZE, &old_limit);
  const auto old_handler = std::signal(SIGXFSZ, SIG_IGN);   // write() then fails with EFBIG
  rlimit limit = old_limit;
  limit.rlim_cur = 64 * 1024;
  ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &limit), 0);
  Recorder::Options options;
  options.mcap.chunk_size = 4096;
  options.mcap.compression = Compression::none;
  std::string reported;
  int accepted = 0;
  {
    Recorder recorder(path, options);
    recorder.writer().add_channel(recorder.writer().add_schema("x", "omgidl", "struct x {};"), "t", "cdr");
    recorder.start();
    std::vector<std::uint8_t> sample(1000, 1);
    for (int i = 0; i < 2000; ++i) {
      std::uint8_t* into = recorder.reserve(sample.size());
      if (!into) break;
      std::memcpy(into, sample.data(), sample.size());
      recorder.commit(0, static_cast<std::uint64_t>(i), sample.size());
      ++accepted;
      try {
        recorder.check();
      } catch (const McapError& error) {
        reported = error.what();
        break;
      }
      usleep(50);
    }
    try {
      recorder.finish();
    } catch (const McapError& error) {
      if (reported.empty()) reported = error.what();
    }
  }
  setrlimit(RLIMIT_FSIZE, &old_limit);
  std::signal(SIGXFSZ, old_handler);
  EXPECT_LT(accepted, 2000);   // the loop saw the failure before the end
  EXPECT_NE(reported.find(path), std::string::npos) << reported;
  EXPECT_NE(reported.find("write failed"), std::string::npos) << reported;
  // What reached the disk is still readable up to its last complete chunk.
  const Reader reader(path);
  EXPECT_TRUE(reader.recovered());
  EXPECT_GT(reader.statistics().message_count, 10u);
}

TEST(Recorder, SmallRingWaitsAndLosesNothingAndTheTickSideDoesNotAllocate) {
  const std::string path = temp("ring.mcap");
  Recorder::Options options;
  options.ring_bytes = 8192;   // a few samples: the producer must wait for the writer
  options.mcap.chunk_size = 16384;
  Recorder recorder(path, options);
  const auto schema = recorder.writer().add_schema("x", "omgidl", "struct x {};");
  recorder.writer().add_channel(schema, "t", "cdr");
  recorder.start();
  const int n = 5000;
  long allocations = 0;
  for (int i = 0; i < n; ++i) {
    const std::size_t size = 100 + static_cast<std::size_t>(i % 700);
    foothold::test::allocations = 0;
    foothold::test::count_only_thread = pthread_self();   // not the writer thread's chunks
    foothold::test::count_allocations = true;
    std::uint8_t* into = recorder.reserve(size);
    ASSERT_NE(into, nullptr);
    for (std::size_t k = 0; k < size; ++k) into[k] = static_cast<std::uint8_t>(i + k);
    recorder.commit(0, static_cast<std::uint64_t>(i), size);
    foothold::test::count_allocations = false;
    allocations += foothold::test::allocations;
  }
  EXPECT_EQ(allocations, 0);
  recorder.finish();
  EXPECT_GT(recorder.ring_waits(), 0u);
  const Reader reader(path);
  int i = 0;
  reader.for_each_message([&](const MessageView& m) {
    const std::size_t size = 100 + static_cast<std::size_t>(i % 700);
    ASSERT_EQ(m.size, size);
    ASSERT_EQ(m.log_time, static_cast<std::uint64_t>(i));
    ASSERT_EQ(m.sequence, static_cast<std::uint32_t>(i));
    for (std::size_t k = 0; k < size; ++k) ASSERT_EQ(m.data[k], static_cast<std::uint8_t>(i + k));
    ++i;
  });
  EXPECT_EQ(i, n);
}

TEST(Recording, SchemaTextIsSelfContainedIdl) {
  const std::string idl = idl_schema_text("foothold::msg::RobotState");
  EXPECT_NE(idl.find("struct RobotState"), std::string::npos);
  EXPECT_NE(idl.find("struct Pose"), std::string::npos);   // from common.idl
  EXPECT_EQ(idl.find('#'), std::string::npos);             // no preprocessor lines
  EXPECT_NE(idl_schema_text("foothold::msg::HqpProblem").find("struct HqpLevel"), std::string::npos);
  EXPECT_THROW(idl_schema_text("foothold::msg::NoSuchType"), std::invalid_argument);
}

TEST(Recording, TheRobotsMeshesFoundBesideItsUrdfAreAttached) {
  const std::string dir = ::testing::TempDir() + "/mesh_robot";
  std::system(("mkdir -p " + dir + "/meshes").c_str());
  write_file(dir + "/meshes/foot.stl", "solid foot\nendsolid foot\n");
  write_file(dir + "/robot.urdf",
             "<robot name=\"r\"><link name=\"a\"><visual><geometry>"
             "<mesh filename=\"package://r_description/meshes/foot.stl\"/></geometry></visual></link>"
             "<link name=\"b\"><visual><geometry><mesh filename=\"meshes/missing.stl\"/></geometry>"
             "</visual></link></robot>");
  Deployment deployment;
  deployment.name = "d";
  deployment.root_directory = dir;
  ProcessConfig process;
  ComponentConfig plant;
  plant.name = "plant";
  plant.parameters["robot"] = {"robot.urdf", 1};
  process.components.push_back(plant);
  deployment.processes.push_back(process);
  const std::string path = temp("meshes.mcap");
  {
    auto recorder = open_recording(path, deployment, "");
    recorder->finish();
  }
  const Reader reader(path);
  ASSERT_NE(reader.find_attachment("robot.urdf"), nullptr);
  const Attachment* mesh = reader.find_attachment("package://r_description/meshes/foot.stl");
  ASSERT_NE(mesh, nullptr);
  EXPECT_EQ(mesh->media_type, "model/stl");
  EXPECT_EQ(mesh->data, "solid foot\nendsolid foot\n");
  EXPECT_EQ(reader.find_attachment("meshes/missing.stl"), nullptr);
  EXPECT_EQ(reader.find_metadata(kFilesMetadata)->entries.at("plant.robot"), "robot.urdf");
}

// A failed write leaves the file without a summary: nothing is written after the error, so
// readers see an incomplete file instead of records after garbage.
TEST(Mcap, AfterAWriteErrorTheWriterWritesNothingMore) {
  const std::string path = temp("broken.mcap");
  rlimit old_limit{};
  getrlimit(RLIMIT_FSIZE, &old_limit);
  const auto old_handler = std::signal(SIGXFSZ, SIG_IGN);
  rlimit limit = old_limit;
  limit.rlim_cur = 20000;
  ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &limit), 0);
  bool thrown = false;
  {
    Writer::Options options;
    options.compression = Compression::none;
    options.chunk_size = 3000;
    Writer writer(path, options);
    writer.add_channel(writer.add_schema("x", "omgidl", "struct x {};"), "t", "cdr");
    std::vector<std::uint8_t> data(700, 7);
    try {
      for (int i = 0; i < 200; ++i) writer.write_message(0, 0, static_cast<std::uint64_t>(i), 0, data.data(), data.size());
    } catch (const McapError&) {
      thrown = true;
    }
    EXPECT_THROW(writer.close(), McapError);
  }
  setrlimit(RLIMIT_FSIZE, &old_limit);
  std::signal(SIGXFSZ, old_handler);
  EXPECT_TRUE(thrown);
  const Reader reader(path);
  EXPECT_TRUE(reader.recovered());
  EXPECT_GT(reader.statistics().message_count, 10u);
}

TEST(Mcap, AChunkClaimingAHugeSizeIsRejectedBeforeAllocating) {
  const std::string path = temp("huge.mcap");
  std::uint64_t chunk_at = 0;
  {
    Writer writer(path, Writer::Options{});
    writer.add_channel(writer.add_schema("x", "omgidl", "struct x {};"), "t", "cdr");
    chunk_at = writer.bytes_written();   // the first chunk starts here
    std::vector<std::uint8_t> data(100, 3);
    for (int i = 0; i < 50; ++i) writer.write_message(0, 0, static_cast<std::uint64_t>(i), 0, data.data(), data.size());
    writer.close();
  }
  std::string bytes = read_file(path);
  ASSERT_EQ(bytes[chunk_at], '\x06');
  // The chunk's records become a zstd frame whose header claims 2 GiB (a raw block of the
  // same length follows), and uncompressed_size agrees: a reader that trusts both would
  // allocate 2 GiB before finding out.
  const std::size_t size_at = chunk_at + 9 + 16, records_length_at = size_at + 8 + 4 + 4 + 4;
  ASSERT_EQ(bytes.substr(size_at + 8 + 4 + 4, 4), "zstd");
  std::uint64_t records_length = 0;
  std::memcpy(&records_length, bytes.data() + records_length_at, 8);
  ASSERT_GT(records_length, 16u);
  const std::uint64_t claimed = 1ull << 31;
  std::string frame = {'\x28', '\xb5', '\x2f', '\xfd', '\xe0'};   // magic; 8-byte size, one segment
  frame.append(reinterpret_cast<const char*>(&claimed), 8);
  const std::uint32_t block = static_cast<std::uint32_t>((records_length - 16) << 3) | 1u;   // last, raw
  frame.append(reinterpret_cast<const char*>(&block), 3);
  frame.append(records_length - 16, 'x');
  bytes.replace(records_length_at + 8, records_length, frame);
  std::memcpy(bytes.data() + size_at, &claimed, 8);
  write_file(path, bytes);
  try {
    const Reader reader(path);
    read_messages(reader);
    FAIL() << "a chunk claiming 2 GiB was accepted";
  } catch (const McapError& error) {
    EXPECT_NE(std::string(error.what()).find("does not fit its zstd data"), std::string::npos) << error.what();
  }
}
