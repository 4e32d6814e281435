// MCAP files (https://mcap.dev/spec, format version 0): the recording format of foothold runs.
//
// Written from the public specification. A file is
//   magic · Header · data section (Schema, Channel, Attachment, Metadata records, then
//   Chunks, each followed by the Message Index records of its channels) · Data End ·
//   summary section (Schemas, Channels, Statistics, Chunk/Attachment/Metadata Indexes,
//   Summary Offsets) · Footer · magic.
// Schemas and channels are written before the first chunk, so that a file whose end is
// missing (a killed process) can still be read up to its last complete chunk.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace foothold::runtime::mcap {

/// A malformed or unreadable file; the message names the file and, where it applies, the
/// byte offset ("FILE: offset N: what was wrong").
class McapError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class Compression { none, zstd };

struct Schema {
  std::uint16_t id = 0;
  std::string name;         ///< e.g. "foothold::msg::RobotState"
  std::string encoding;     ///< e.g. "omgidl"
  std::string data;         ///< e.g. the IDL text
};

struct ChannelInfo {
  std::uint16_t id = 0;
  std::uint16_t schema_id = 0;
  std::string topic;
  std::string message_encoding;   ///< e.g. "cdr"
  std::map<std::string, std::string> metadata;
};

struct Attachment {
  std::uint64_t log_time = 0, create_time = 0;   ///< ns
  std::string name, media_type;
  std::string data;
};

struct Metadata {
  std::string name;
  std::map<std::string, std::string> entries;
};

struct Statistics {
  std::uint64_t message_count = 0;
  std::uint64_t message_start_time = 0, message_end_time = 0;   ///< ns
  std::uint32_t chunk_count = 0;
  std::map<std::uint16_t, std::uint64_t> channel_message_counts;
};

/// A message as read: `data` points into the reader's buffers and stays valid until the
/// callback returns.
struct MessageView {
  std::uint16_t channel_id = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time = 0, publish_time = 0;   ///< ns
  const std::uint8_t* data = nullptr;
  std::size_t size = 0;
};

/// Writes an MCAP file. Not thread-safe: one thread writes (the recorder's writer thread).
/// Every write goes to the file descriptor when a record or chunk is complete, so a process
/// killed mid-run leaves every complete chunk on disk.
class Writer {
 public:
  struct Options {
    Compression compression = Compression::zstd;
    int zstd_level = 3;
    std::size_t chunk_size = 1u << 20;   ///< uncompressed bytes that close a chunk
    std::string profile;                 ///< Header.profile ("" for a custom profile)
    std::string library = "foothold";
    bool crc = true;                     ///< chunk, attachment and summary CRCs (0: not computed)
  };

  /// Creates (truncates) the file. Throws McapError naming the path if it cannot.
  Writer(const std::string& path, const Options& options);
  ~Writer();   ///< Closes the file if close() was not called (without throwing).
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  /// Schema, channel, attachment and metadata records; before the first message.
  std::uint16_t add_schema(const std::string& name, const std::string& encoding,
                           const std::string& data);
  std::uint16_t add_channel(std::uint16_t schema_id, const std::string& topic,
                            const std::string& message_encoding,
                            const std::map<std::string, std::string>& metadata = {});
  void add_attachment(const Attachment& attachment);
  void add_metadata(const Metadata& metadata);

  /// Appends a message to the open chunk; writes the chunk when it reaches chunk_size.
  void write_message(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time,
                     std::uint64_t publish_time, const std::uint8_t* data, std::size_t size);
  /// Writes the open chunk (if any) to the file now.
  void flush_chunk();
  /// Writes the last chunk, the summary and the footer, and closes the file. Throws McapError
  /// on a write error. Idempotent.
  void close();
  /// Closes the file as it is, without summary (after a failure: readers then see an
  /// incomplete file, read up to its last complete record). Idempotent.
  void abandon();

  const std::string& path() const { return path_; }
  const std::vector<Schema>& schemas() const { return schemas_; }
  const std::vector<ChannelInfo>& channels() const { return channels_; }
  /// Bytes written to the file so far.
  std::uint64_t bytes_written() const { return offset_; }
  const Statistics& statistics() const { return stats_; }

 private:
  struct ChunkIndex;
  void write_bytes(const void* data, std::size_t size);
  void write_record(std::uint8_t opcode, const std::string& body);

  std::string path_;
  Options options_;
  int fd_ = -1;
  std::uint64_t offset_ = 0;
  std::vector<Schema> schemas_;
  std::vector<ChannelInfo> channels_;
  struct AttachmentIndex { std::uint64_t offset, length, log_time, create_time, data_size;
                           std::string name, media_type; };
  std::vector<AttachmentIndex> attachment_indexes_;
  struct MetadataIndex { std::uint64_t offset, length; std::string name; };
  std::vector<MetadataIndex> metadata_indexes_;
  std::vector<ChunkIndex> chunk_indexes_;
  Statistics stats_;
  std::uint32_t attachment_count_ = 0, metadata_count_ = 0;

  // The open chunk: records (uncompressed), its time range and per-channel message indexes.
  std::string chunk_;
  std::uint64_t chunk_start_time_ = 0, chunk_end_time_ = 0;
  std::map<std::uint16_t, std::vector<std::pair<std::uint64_t, std::uint64_t>>> chunk_messages_;
  std::string compressed_;
  struct ZstdContext;
  std::unique_ptr<ZstdContext> zstd_;
  bool closed_ = false;
  bool broken_ = false;   // a write failed: nothing more is written
};

/// Reads an MCAP file (memory-mapped). With a summary section, its records are used;
/// without one (a file whose writer was killed) the data section is scanned up to the last
/// complete record, and `recovered()` says so. Every length is checked against the file:
/// a truncated, corrupt or non-MCAP file throws McapError naming the file and the offset.
class Reader {
 public:
  explicit Reader(const std::string& path);
  ~Reader();
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;

  const std::string& path() const { return path_; }
  std::uint64_t file_size() const { return size_; }
  const std::string& profile() const { return profile_; }
  const std::string& library() const { return library_; }
  const std::map<std::uint16_t, Schema>& schemas() const { return schemas_; }
  const std::map<std::uint16_t, ChannelInfo>& channels() const { return channels_; }
  const std::vector<Attachment>& attachments() const { return attachments_; }
  const std::vector<Metadata>& metadata() const { return metadata_; }
  /// Statistics of the summary; or, for a recovered file, counted while scanning.
  const Statistics& statistics() const { return statistics_; }
  /// True when the file had no (valid) footer: read up to its last complete chunk.
  bool recovered() const { return recovered_; }
  /// What the scan of a recovered file stopped at ("" for a complete file).
  const std::string& recovery_note() const { return recovery_note_; }

  const Metadata* find_metadata(const std::string& name) const;
  const Attachment* find_attachment(const std::string& name) const;

  /// Every message, in file order (chunk after chunk). Chunk CRCs are checked.
  template <class F>
  void for_each_message(F&& callback) const {
    for_each_message_impl([](void* f, const MessageView& m) { (*static_cast<F*>(f))(m); },
                          &callback);
  }

 private:
  void for_each_message_impl(void (*fn)(void*, const MessageView&), void* context) const;
  void read_summary(std::uint64_t summary_start, std::uint64_t footer_at);
  void scan_data_section(bool stop_at_damage);
  [[noreturn]] void fail(std::uint64_t offset, const std::string& what) const;

  std::string path_;
  const std::uint8_t* bytes_ = nullptr;
  std::uint64_t size_ = 0;
  std::string profile_, library_;
  std::map<std::uint16_t, Schema> schemas_;
  std::map<std::uint16_t, ChannelInfo> channels_;
  std::vector<Attachment> attachments_;
  std::vector<Metadata> metadata_;
  Statistics statistics_;
  struct ChunkRef { std::uint64_t offset, length; };
  std::vector<ChunkRef> chunks_;
  std::vector<std::uint64_t> loose_messages_;   // Message records outside chunks (offsets)
  bool recovered_ = false;
  std::string recovery_note_;
};

/// CRC-32 (ISO-HDLC, zlib's), as the specification's CRC fields.
std::uint32_t crc32(const void* data, std::size_t size, std::uint32_t crc = 0);

}  // namespace foothold::runtime::mcap
