// MCAP writer and reader, from the public specification (https://mcap.dev/spec).
#include "foothold/runtime/mcap.hpp"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>
#include <zstd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

namespace foothold::runtime::mcap {
namespace {

constexpr std::uint8_t kMagic[8] = {0x89, 'M', 'C', 'A', 'P', 0x30, '\r', '\n'};
constexpr std::size_t kRecordPrefix = 1 + 8;            // opcode, u64 length
constexpr std::size_t kFooterRecord = kRecordPrefix + 8 + 8 + 4;

enum Op : std::uint8_t {
  kHeader = 0x01, kFooter = 0x02, kSchema = 0x03, kChannel = 0x04, kMessage = 0x05,
  kChunk = 0x06, kMessageIndex = 0x07, kChunkIndex = 0x08, kAttachment = 0x09,
  kAttachmentIndex = 0x0A, kStatistics = 0x0B, kMetadata = 0x0C, kMetadataIndex = 0x0D,
  kSummaryOffset = 0x0E, kDataEnd = 0x0F
};

// Little-endian serialisation into a string (the build is little-endian x86-64/aarch64;
// the static_assert keeps it honest).
static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "MCAP writer assumes little endian");

template <class T>
void put(std::string& out, T value) {
  out.append(reinterpret_cast<const char*>(&value), sizeof(T));
}
void put_string(std::string& out, const std::string& s) {
  put<std::uint32_t>(out, static_cast<std::uint32_t>(s.size()));
  out += s;
}
void put_string_map(std::string& out, const std::map<std::string, std::string>& map) {
  std::string body;
  for (const auto& [key, value] : map) {
    put_string(body, key);
    put_string(body, value);
  }
  put_string(out, body);   // u32 byte length, then the entries
}
std::string record(std::uint8_t opcode, const std::string& body) {
  std::string out;
  out.reserve(kRecordPrefix + body.size());
  put<std::uint8_t>(out, opcode);
  put<std::uint64_t>(out, body.size());
  out += body;
  return out;
}

std::string schema_body(const Schema& s) {
  std::string b;
  put<std::uint16_t>(b, s.id);
  put_string(b, s.name);
  put_string(b, s.encoding);
  put_string(b, s.data);
  return b;
}
std::string channel_body(const ChannelInfo& c) {
  std::string b;
  put<std::uint16_t>(b, c.id);
  put<std::uint16_t>(b, c.schema_id);
  put_string(b, c.topic);
  put_string(b, c.message_encoding);
  put_string_map(b, c.metadata);
  return b;
}

std::string errno_text() { return std::strerror(errno); }

// Bounds-checked little-endian cursor over [begin, end) of a mapped file; `base` is the
// file's first byte, for offsets in messages.
class Cursor {
 public:
  Cursor(const Reader& reader, const std::uint8_t* base, std::uint64_t begin, std::uint64_t end,
         std::string what)
      : reader_(reader), base_(base), pos_(begin), end_(end), what_(std::move(what)) {}
  template <class T>
  T get() {
    need(sizeof(T));
    T value;
    std::memcpy(&value, base_ + pos_, sizeof(T));
    pos_ += sizeof(T);
    return value;
  }
  std::string string() {
    const auto n = get<std::uint32_t>();
    return bytes(n);
  }
  std::string bytes(std::uint64_t n) {
    need(n);
    std::string s(reinterpret_cast<const char*>(base_ + pos_), n);
    pos_ += n;
    return s;
  }
  std::map<std::string, std::string> string_map() {
    const auto n = get<std::uint32_t>();
    need(n);
    Cursor inner(reader_, base_, pos_, pos_ + n, what_);
    std::map<std::string, std::string> map;
    while (!inner.done()) {
      std::string key = inner.string();
      map[key] = inner.string();
    }
    pos_ += n;
    return map;
  }
  void skip(std::uint64_t n) { need(n); pos_ += n; }
  bool done() const { return pos_ >= end_; }
  std::uint64_t pos() const { return pos_; }
  std::uint64_t left() const { return end_ - pos_; }
  void need(std::uint64_t n) const {
    if (n > end_ - pos_)
      throw McapError(reader_.path() + ": offset " + std::to_string(pos_) + ": " + what_ +
                      " needs " + std::to_string(n) + " bytes, " + std::to_string(end_ - pos_) +
                      " left");
  }

 private:
  const Reader& reader_;
  const std::uint8_t* base_;
  std::uint64_t pos_, end_;
  std::string what_;
};

// Record bodies shared by the summary and the data section.
Schema read_schema(Cursor& r) {
  Schema s;
  s.id = r.get<std::uint16_t>();
  s.name = r.string();
  s.encoding = r.string();
  s.data = r.string();
  return s;
}
ChannelInfo read_channel(Cursor& r) {
  ChannelInfo c;
  c.id = r.get<std::uint16_t>();
  c.schema_id = r.get<std::uint16_t>();
  c.topic = r.string();
  c.message_encoding = r.string();
  c.metadata = r.string_map();
  return c;
}
/// An attachment's fields up to its CRC (the cursor is then at the CRC).
Attachment read_attachment(Cursor& r) {
  Attachment a;
  a.log_time = r.get<std::uint64_t>();
  a.create_time = r.get<std::uint64_t>();
  a.name = r.string();
  a.media_type = r.string();
  a.data = r.bytes(r.get<std::uint64_t>());
  return a;
}
Metadata read_metadata(Cursor& r) {
  Metadata m;
  m.name = r.string();
  m.entries = r.string_map();
  return m;
}

}  // namespace

std::uint32_t crc32(const void* data, std::size_t size, std::uint32_t crc) {
  const auto* p = static_cast<const Bytef*>(data);
  while (size > 0) {   // zlib takes uInt lengths
    const auto n = static_cast<uInt>(std::min<std::size_t>(size, 1u << 30));
    crc = static_cast<std::uint32_t>(::crc32(crc, p, n));
    p += n;
    size -= n;
  }
  return crc;
}

// ------------------------------------------------------------------------------------------
// Writer

struct Writer::ChunkIndex {
  std::uint64_t start_time, end_time, offset, length;
  std::map<std::uint16_t, std::uint64_t> message_index_offsets;
  std::uint64_t message_index_length, compressed_size, uncompressed_size;
};

struct Writer::ZstdContext {
  ZSTD_CCtx* context = ZSTD_createCCtx();
  ~ZstdContext() { ZSTD_freeCCtx(context); }
};

Writer::Writer(const std::string& path, const Options& options)
    : path_(path), options_(options) {
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) throw McapError("cannot create recording '" + path + "': " + errno_text());
  if (options_.compression == Compression::zstd) {
    zstd_ = std::make_unique<ZstdContext>();
    if (!zstd_->context) throw McapError(path + ": cannot create a zstd context");
    ZSTD_CCtx_setParameter(zstd_->context, ZSTD_c_compressionLevel, options_.zstd_level);
    compressed_.resize(ZSTD_compressBound(options_.chunk_size + (64u << 10)));
  }
  chunk_.reserve(options_.chunk_size + (64u << 10));
  write_bytes(kMagic, sizeof kMagic);
  std::string header;
  put_string(header, options_.profile);
  put_string(header, options_.library);
  write_record(kHeader, header);
}

Writer::~Writer() {
  if (closed_ || fd_ < 0) return;
  try {
    if (broken_) abandon();
    else close();
  } catch (...) {   // a destructor must not throw; close() is the checked path
  }
}

void Writer::abandon() {
  closed_ = true;
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

void Writer::write_bytes(const void* data, std::size_t size) {
  // After a failed write the file ends inside a record: writing more (a later chunk, a
  // summary) would put records after garbage, so nothing more is written.
  if (broken_ || fd_ < 0)
    throw McapError("recording '" + path_ + "': not writable after an earlier write error");
  const auto* p = static_cast<const char*>(data);
  while (size > 0) {
    const ssize_t n = ::write(fd_, p, size);
    if (n < 0) {
      if (errno == EINTR) continue;
      broken_ = true;
      throw McapError("recording '" + path_ + "': write failed at offset " +
                      std::to_string(offset_) + ": " + errno_text());
    }
    p += n;
    size -= static_cast<std::size_t>(n);
    offset_ += static_cast<std::uint64_t>(n);
  }
}

void Writer::write_record(std::uint8_t opcode, const std::string& body) {
  const std::string r = record(opcode, body);
  write_bytes(r.data(), r.size());
}

std::uint16_t Writer::add_schema(const std::string& name, const std::string& encoding,
                                 const std::string& data) {
  Schema schema{static_cast<std::uint16_t>(schemas_.size() + 1), name, encoding, data};
  write_record(kSchema, schema_body(schema));
  schemas_.push_back(std::move(schema));
  return schemas_.back().id;
}

std::uint16_t Writer::add_channel(std::uint16_t schema_id, const std::string& topic,
                                  const std::string& message_encoding,
                                  const std::map<std::string, std::string>& metadata) {
  ChannelInfo channel{static_cast<std::uint16_t>(channels_.size()), schema_id, topic,
                      message_encoding, metadata};
  write_record(kChannel, channel_body(channel));
  channels_.push_back(std::move(channel));
  return channels_.back().id;
}

void Writer::add_attachment(const Attachment& a) {
  std::string body;
  put<std::uint64_t>(body, a.log_time);
  put<std::uint64_t>(body, a.create_time);
  put_string(body, a.name);
  put_string(body, a.media_type);
  put<std::uint64_t>(body, a.data.size());
  body += a.data;
  put<std::uint32_t>(body, options_.crc ? crc32(body.data(), body.size()) : 0);
  const std::uint64_t offset = offset_;
  write_record(kAttachment, body);
  attachment_indexes_.push_back({offset, offset_ - offset, a.log_time, a.create_time,
                                 a.data.size(), a.name, a.media_type});
  ++attachment_count_;
}

void Writer::add_metadata(const Metadata& m) {
  std::string body;
  put_string(body, m.name);
  put_string_map(body, m.entries);
  const std::uint64_t offset = offset_;
  write_record(kMetadata, body);
  metadata_indexes_.push_back({offset, offset_ - offset, m.name});
  ++metadata_count_;
}

void Writer::write_message(std::uint16_t channel_id, std::uint32_t sequence,
                           std::uint64_t log_time, std::uint64_t publish_time,
                           const std::uint8_t* data, std::size_t size) {
  if (chunk_.empty()) chunk_start_time_ = chunk_end_time_ = log_time;
  chunk_start_time_ = std::min(chunk_start_time_, log_time);
  chunk_end_time_ = std::max(chunk_end_time_, log_time);
  chunk_messages_[channel_id].emplace_back(log_time, chunk_.size());
  put<std::uint8_t>(chunk_, kMessage);
  put<std::uint64_t>(chunk_, 2 + 4 + 8 + 8 + size);
  put<std::uint16_t>(chunk_, channel_id);
  put<std::uint32_t>(chunk_, sequence);
  put<std::uint64_t>(chunk_, log_time);
  put<std::uint64_t>(chunk_, publish_time);
  chunk_.append(reinterpret_cast<const char*>(data), size);

  if (stats_.message_count == 0) stats_.message_start_time = stats_.message_end_time = log_time;
  ++stats_.message_count;
  stats_.message_start_time = std::min(stats_.message_start_time, log_time);
  stats_.message_end_time = std::max(stats_.message_end_time, log_time);
  ++stats_.channel_message_counts[channel_id];
  if (chunk_.size() >= options_.chunk_size) flush_chunk();
}

void Writer::flush_chunk() {
  if (chunk_.empty()) return;
  const char* records = chunk_.data();
  std::size_t records_size = chunk_.size();
  std::string compression;
  if (zstd_) {
    if (compressed_.size() < ZSTD_compressBound(chunk_.size()))
      compressed_.resize(ZSTD_compressBound(chunk_.size()));
    const std::size_t n = ZSTD_compress2(zstd_->context, compressed_.data(), compressed_.size(),
                                         chunk_.data(), chunk_.size());
    if (ZSTD_isError(n))
      throw McapError("recording '" + path_ + "': zstd: " + ZSTD_getErrorName(n));
    records = compressed_.data();
    records_size = n;
    compression = "zstd";
  }
  std::string head;
  put<std::uint64_t>(head, chunk_start_time_);
  put<std::uint64_t>(head, chunk_end_time_);
  put<std::uint64_t>(head, chunk_.size());
  put<std::uint32_t>(head, options_.crc ? crc32(chunk_.data(), chunk_.size()) : 0);
  put_string(head, compression);
  put<std::uint64_t>(head, records_size);

  ChunkIndex index{};
  index.start_time = chunk_start_time_;
  index.end_time = chunk_end_time_;
  index.offset = offset_;
  index.compressed_size = records_size;
  index.uncompressed_size = chunk_.size();
  // The chunk, then its message indexes, each written whole: a killed process leaves complete
  // records and at most one truncated record at the end, which readers recognise.
  std::string out;
  out.reserve(kRecordPrefix + head.size() + 64);
  put<std::uint8_t>(out, kChunk);
  put<std::uint64_t>(out, head.size() + records_size);
  out += head;
  std::string indexes;
  std::uint64_t index_offset = offset_ + out.size() + records_size;
  index.length = out.size() + records_size;
  for (const auto& [channel, entries] : chunk_messages_) {
    std::string body;
    put<std::uint16_t>(body, channel);
    put<std::uint32_t>(body, static_cast<std::uint32_t>(entries.size() * 16));
    for (const auto& [time, offset] : entries) {
      put<std::uint64_t>(body, time);
      put<std::uint64_t>(body, offset);
    }
    const std::string r = record(kMessageIndex, body);
    index.message_index_offsets[channel] = index_offset;
    index_offset += r.size();
    indexes += r;
  }
  index.message_index_length = indexes.size();
  write_bytes(out.data(), out.size());
  write_bytes(records, records_size);
  write_bytes(indexes.data(), indexes.size());
  chunk_indexes_.push_back(std::move(index));
  ++stats_.chunk_count;
  chunk_.clear();
  for (auto& [channel, entries] : chunk_messages_) entries.clear();
  chunk_messages_.clear();
}

void Writer::close() {
  if (closed_) return;
  if (broken_) {
    abandon();
    throw McapError("recording '" + path_ + "': closed without its summary after a write error");
  }
  closed_ = true;
  try {
    flush_chunk();
    std::string data_end;
    put<std::uint32_t>(data_end, 0);   // data section CRC: not computed (allowed by the spec)
    write_record(kDataEnd, data_end);

    // Summary: one group per record kind, each listed by a Summary Offset record.
    const std::uint64_t summary_start = offset_;
    std::string summary;
    std::vector<std::tuple<std::uint8_t, std::uint64_t, std::uint64_t>> groups;
    auto group = [&](std::uint8_t opcode, const std::vector<std::string>& bodies) {
      if (bodies.empty()) return;
      const std::uint64_t start = summary_start + summary.size();
      for (const auto& b : bodies) summary += record(opcode, b);
      groups.emplace_back(opcode, start, summary_start + summary.size() - start);
    };
    std::vector<std::string> bodies;
    for (const auto& s : schemas_) bodies.push_back(schema_body(s));
    group(kSchema, bodies);
    bodies.clear();
    for (const auto& c : channels_) bodies.push_back(channel_body(c));
    group(kChannel, bodies);
    {
      std::string b;
      put<std::uint64_t>(b, stats_.message_count);
      put<std::uint16_t>(b, static_cast<std::uint16_t>(schemas_.size()));
      put<std::uint32_t>(b, static_cast<std::uint32_t>(channels_.size()));
      put<std::uint32_t>(b, attachment_count_);
      put<std::uint32_t>(b, metadata_count_);
      put<std::uint32_t>(b, stats_.chunk_count);
      put<std::uint64_t>(b, stats_.message_start_time);
      put<std::uint64_t>(b, stats_.message_end_time);
      std::string counts;
      for (const auto& [channel, count] : stats_.channel_message_counts) {
        put<std::uint16_t>(counts, channel);
        put<std::uint64_t>(counts, count);
      }
      put<std::uint32_t>(b, static_cast<std::uint32_t>(counts.size()));
      b += counts;
      group(kStatistics, {b});
    }
    bodies.clear();
    for (const auto& c : chunk_indexes_) {
      std::string b;
      put<std::uint64_t>(b, c.start_time);
      put<std::uint64_t>(b, c.end_time);
      put<std::uint64_t>(b, c.offset);
      put<std::uint64_t>(b, c.length);
      put<std::uint32_t>(b, static_cast<std::uint32_t>(c.message_index_offsets.size() * 10));
      for (const auto& [channel, offset] : c.message_index_offsets) {
        put<std::uint16_t>(b, channel);
        put<std::uint64_t>(b, offset);
      }
      put<std::uint64_t>(b, c.message_index_length);
      put_string(b, options_.compression == Compression::zstd ? "zstd" : "");
      put<std::uint64_t>(b, c.compressed_size);
      put<std::uint64_t>(b, c.uncompressed_size);
      bodies.push_back(std::move(b));
    }
    group(kChunkIndex, bodies);
    bodies.clear();
    for (const auto& a : attachment_indexes_) {
      std::string b;
      put<std::uint64_t>(b, a.offset);
      put<std::uint64_t>(b, a.length);
      put<std::uint64_t>(b, a.log_time);
      put<std::uint64_t>(b, a.create_time);
      put<std::uint64_t>(b, a.data_size);
      put_string(b, a.name);
      put_string(b, a.media_type);
      bodies.push_back(std::move(b));
    }
    group(kAttachmentIndex, bodies);
    bodies.clear();
    for (const auto& m : metadata_indexes_) {
      std::string b;
      put<std::uint64_t>(b, m.offset);
      put<std::uint64_t>(b, m.length);
      put_string(b, m.name);
      bodies.push_back(std::move(b));
    }
    group(kMetadataIndex, bodies);
    const std::uint64_t summary_offset_start = summary_start + summary.size();
    for (const auto& [opcode, start, length] : groups) {
      std::string b;
      put<std::uint8_t>(b, opcode);
      put<std::uint64_t>(b, start);
      put<std::uint64_t>(b, length);
      summary += record(kSummaryOffset, b);
    }
    // Footer: its CRC covers the summary section and the footer up to the CRC field.
    std::string footer;
    put<std::uint8_t>(footer, kFooter);
    put<std::uint64_t>(footer, 8 + 8 + 4);
    put<std::uint64_t>(footer, summary_start);
    put<std::uint64_t>(footer, summary_offset_start);
    std::uint32_t crc = crc32(summary.data(), summary.size());
    crc = crc32(footer.data(), footer.size(), crc);
    put<std::uint32_t>(footer, options_.crc ? crc : 0);
    summary += footer;
    summary.append(reinterpret_cast<const char*>(kMagic), sizeof kMagic);
    write_bytes(summary.data(), summary.size());
  } catch (...) {
    ::close(fd_);
    fd_ = -1;
    throw;
  }
  if (::close(fd_) != 0) {
    fd_ = -1;
    throw McapError("recording '" + path_ + "': close failed: " + errno_text());
  }
  fd_ = -1;
}

// ------------------------------------------------------------------------------------------
// Reader

void Reader::fail(std::uint64_t offset, const std::string& what) const {
  throw McapError(path_ + ": offset " + std::to_string(offset) + ": " + what);
}

Reader::Reader(const std::string& path) : path_(path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw McapError("cannot open '" + path + "': " + errno_text());
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    throw McapError(path + ": not a regular file");
  }
  size_ = static_cast<std::uint64_t>(st.st_size);
  if (size_ > 0) {
    void* map = ::mmap(nullptr, size_, PROT_READ, MAP_PRIVATE, fd, 0);
    ::close(fd);
    if (map == MAP_FAILED) throw McapError("cannot map '" + path + "': " + errno_text());
    bytes_ = static_cast<const std::uint8_t*>(map);
  } else {
    ::close(fd);
  }
  try {
    if (size_ < sizeof kMagic || std::memcmp(bytes_, kMagic, sizeof kMagic) != 0)
      fail(0, "not an MCAP file (no MCAP magic at the start)");
    Cursor header(*this, bytes_, sizeof kMagic, size_, "the header record");
    if (header.get<std::uint8_t>() != kHeader) fail(sizeof kMagic, "the first record is not a Header");
    const auto length = header.get<std::uint64_t>();
    header.need(length);
    Cursor body(*this, bytes_, header.pos(), header.pos() + length, "the header record");
    profile_ = body.string();
    library_ = body.string();

    // A complete file ends with Footer + magic, and its summary section lists everything.
    bool complete = size_ >= sizeof kMagic * 2 + kFooterRecord &&
                    std::memcmp(bytes_ + size_ - sizeof kMagic, kMagic, sizeof kMagic) == 0 &&
                    bytes_[size_ - sizeof kMagic - kFooterRecord] == kFooter;
    std::uint64_t summary_start = 0;
    if (complete) {
      const std::uint64_t footer_at = size_ - sizeof kMagic - kFooterRecord;
      Cursor footer(*this, bytes_, footer_at + 1, footer_at + kFooterRecord, "the footer");
      if (footer.get<std::uint64_t>() != 20) fail(footer_at, "footer record of the wrong length");
      summary_start = footer.get<std::uint64_t>();
      footer.get<std::uint64_t>();   // summary offset start: not needed to read the summary
      const auto crc = footer.get<std::uint32_t>();
      if (summary_start == 0 || summary_start > footer_at) {
        complete = false;
      } else if (crc != 0 && crc != crc32(bytes_ + summary_start,
                                          footer_at + kFooterRecord - 4 - summary_start)) {
        fail(summary_start, "summary section CRC mismatch");
      }
      if (complete) {
        read_summary(summary_start, footer_at);
        std::sort(chunks_.begin(), chunks_.end(),
                  [](const ChunkRef& a, const ChunkRef& b) { return a.offset < b.offset; });
        // A summary without chunk indexes (another writer's) is read by scanning.
        if (chunks_.empty() && statistics_.message_count > 0) {
          schemas_.clear();
          channels_.clear();
          attachments_.clear();
          metadata_.clear();
          scan_data_section(false);
        }
      }
    }
    if (!complete) {
      recovered_ = true;
      scan_data_section(true);
      // Count what can be read, since there is no Statistics record.
      statistics_ = Statistics{};
      statistics_.chunk_count = static_cast<std::uint32_t>(chunks_.size());
      bool first = true;
      for_each_message([&](const MessageView& m) {
        if (first) statistics_.message_start_time = statistics_.message_end_time = m.log_time;
        first = false;
        ++statistics_.message_count;
        statistics_.message_start_time = std::min(statistics_.message_start_time, m.log_time);
        statistics_.message_end_time = std::max(statistics_.message_end_time, m.log_time);
        ++statistics_.channel_message_counts[m.channel_id];
      });
    }
  } catch (...) {
    if (bytes_) ::munmap(const_cast<std::uint8_t*>(bytes_), size_);
    bytes_ = nullptr;
    throw;
  }
}

// The summary section: schemas, channels, statistics, and the records its indexes point to.
void Reader::read_summary(std::uint64_t summary_start, std::uint64_t footer_at) {
  Cursor summary(*this, bytes_, summary_start, footer_at, "a summary record");
  while (!summary.done()) {
    const std::uint64_t at = summary.pos();
    const auto op = summary.get<std::uint8_t>();
    const auto len = summary.get<std::uint64_t>();
    summary.need(len);
    Cursor r(*this, bytes_, summary.pos(), summary.pos() + len, "a summary record");
    summary.skip(len);
    if (op == kSchema) {
      Schema schema = read_schema(r);
      schemas_[schema.id] = std::move(schema);
    } else if (op == kChannel) {
      ChannelInfo channel = read_channel(r);
      channels_[channel.id] = std::move(channel);
    } else if (op == kStatistics) {
      statistics_.message_count = r.get<std::uint64_t>();
      r.get<std::uint16_t>();
      r.get<std::uint32_t>();
      r.get<std::uint32_t>();
      r.get<std::uint32_t>();
      statistics_.chunk_count = r.get<std::uint32_t>();
      statistics_.message_start_time = r.get<std::uint64_t>();
      statistics_.message_end_time = r.get<std::uint64_t>();
      const auto n = r.get<std::uint32_t>();
      r.need(n);
      if (n % 10 != 0) fail(at, "statistics: channel counts of a wrong length");
      for (std::uint32_t i = 0; i < n / 10; ++i) {
        const auto channel = r.get<std::uint16_t>();
        statistics_.channel_message_counts[channel] = r.get<std::uint64_t>();
      }
    } else if (op == kChunkIndex) {
      r.get<std::uint64_t>();
      r.get<std::uint64_t>();
      const auto offset = r.get<std::uint64_t>();
      const auto extent = r.get<std::uint64_t>();
      if (offset < sizeof kMagic || offset > summary_start || extent > summary_start - offset)
        fail(at, "chunk index points outside the data section");
      chunks_.push_back({offset, extent});
    } else if (op == kAttachmentIndex) {
      const auto offset = r.get<std::uint64_t>();
      const auto extent = r.get<std::uint64_t>();
      if (offset > summary_start || extent > summary_start - offset)
        fail(at, "attachment index points outside the data section");
      Cursor a(*this, bytes_, offset, offset + extent, "an attachment");
      if (a.get<std::uint8_t>() != kAttachment) fail(offset, "not an attachment record");
      const auto alen = a.get<std::uint64_t>();
      a.need(alen);
      Attachment att = read_attachment(a);
      const std::uint64_t crc_at = a.pos();
      const auto acrc = a.get<std::uint32_t>();
      if (acrc != 0 && acrc != crc32(bytes_ + offset + kRecordPrefix, crc_at - offset - kRecordPrefix))
        fail(offset, "attachment '" + att.name + "' CRC mismatch");
      attachments_.push_back(std::move(att));
    } else if (op == kMetadataIndex) {
      const auto offset = r.get<std::uint64_t>();
      const auto extent = r.get<std::uint64_t>();
      if (offset > summary_start || extent > summary_start - offset)
        fail(at, "metadata index points outside the data section");
      Cursor m(*this, bytes_, offset, offset + extent, "a metadata record");
      if (m.get<std::uint8_t>() != kMetadata) fail(offset, "not a metadata record");
      m.get<std::uint64_t>();
      metadata_.push_back(read_metadata(m));
    }
  }
}

Reader::~Reader() {
  if (bytes_) ::munmap(const_cast<std::uint8_t*>(bytes_), size_);
}

void Reader::scan_data_section(bool stop_at_damage) {
  // After the magic and the header record.
  std::uint64_t pos = sizeof kMagic;
  {
    Cursor c(*this, bytes_, pos, size_, "the header record");
    c.get<std::uint8_t>();
    const auto length = c.get<std::uint64_t>();
    pos = c.pos() + length;
  }
  while (pos < size_) {
    if (size_ - pos < kRecordPrefix) {
      if (!stop_at_damage) fail(pos, "truncated record");
      recovery_note_ = "offset " + std::to_string(pos) + ": the file ends inside a record prefix";
      return;
    }
    const std::uint8_t op = bytes_[pos];
    std::uint64_t len;
    std::memcpy(&len, bytes_ + pos + 1, 8);
    if (len > size_ - pos - kRecordPrefix) {
      if (!stop_at_damage) fail(pos, "record of " + std::to_string(len) + " bytes runs past the end");
      recovery_note_ = "offset " + std::to_string(pos) + ": the file ends inside a record (opcode " +
                       std::to_string(op) + ", " + std::to_string(len) + " bytes)";
      return;
    }
    if (op == 0 || op == kFooter) {   // opcode 0 is not a record: garbage after a kill
      if (op == 0 && stop_at_damage) {
        recovery_note_ = "offset " + std::to_string(pos) + ": not a record (opcode 0)";
        return;
      }
      if (op == 0) fail(pos, "opcode 0 is not a record");
      return;
    }
    const std::uint64_t body = pos + kRecordPrefix;
    Cursor r(*this, bytes_, body, body + len, "a data-section record");
    if (op == kDataEnd) return;
    if (op == kSchema) {
      Schema schema = read_schema(r);
      schemas_[schema.id] = std::move(schema);
    } else if (op == kChannel) {
      ChannelInfo channel = read_channel(r);
      channels_[channel.id] = std::move(channel);
    } else if (op == kAttachment) {
      attachments_.push_back(read_attachment(r));
    } else if (op == kMetadata) {
      metadata_.push_back(read_metadata(r));
    } else if (op == kChunk) {
      chunks_.push_back({pos, kRecordPrefix + len});
    } else if (op == kMessage) {
      loose_messages_.push_back(pos);
    }
    pos = body + len;
  }
  if (stop_at_damage)
    recovery_note_ = "offset " + std::to_string(pos) + ": the file ends after a complete record, "
                     "with no summary and no footer";
}

const Metadata* Reader::find_metadata(const std::string& name) const {
  for (const auto& m : metadata_)
    if (m.name == name) return &m;
  return nullptr;
}

const Attachment* Reader::find_attachment(const std::string& name) const {
  for (const auto& a : attachments_)
    if (a.name == name) return &a;
  return nullptr;
}

void Reader::for_each_message_impl(void (*fn)(void*, const MessageView&), void* context) const {
  auto message = [&](const std::uint8_t* base, std::uint64_t at, std::uint64_t len,
                     std::uint64_t file_offset) {
    Cursor m(*this, base, at, at + len,
             base == bytes_ ? std::string("a message record")
                            : "(offset within the uncompressed chunk at file offset " +
                                  std::to_string(file_offset) + ") a message record");
    MessageView view;
    view.channel_id = m.get<std::uint16_t>();
    view.sequence = m.get<std::uint32_t>();
    view.log_time = m.get<std::uint64_t>();
    view.publish_time = m.get<std::uint64_t>();
    view.data = base + m.pos();
    view.size = m.left();
    if (channels_.find(view.channel_id) == channels_.end())
      fail(file_offset, "message on channel " + std::to_string(view.channel_id) +
                            ", which no channel record defines");
    fn(context, view);
  };
  for (const std::uint64_t at : loose_messages_) {
    std::uint64_t len;
    std::memcpy(&len, bytes_ + at + 1, 8);
    message(bytes_, at + kRecordPrefix, len, at);
  }
  std::vector<std::uint8_t> buffer;
  ZSTD_DCtx* dctx = nullptr;
  struct Free { ZSTD_DCtx*& d; ~Free() { if (d) ZSTD_freeDCtx(d); } } free_dctx{dctx};
  for (const auto& chunk : chunks_) {
    Cursor c(*this, bytes_, chunk.offset, chunk.offset + chunk.length, "a chunk record");
    if (c.get<std::uint8_t>() != kChunk) fail(chunk.offset, "chunk index points to a record that is not a chunk");
    const auto len = c.get<std::uint64_t>();
    c.need(len);
    c.get<std::uint64_t>();
    c.get<std::uint64_t>();
    const auto uncompressed_size = c.get<std::uint64_t>();
    const auto crc = c.get<std::uint32_t>();
    const std::string compression = c.string();
    const auto records_size = c.get<std::uint64_t>();
    c.need(records_size);
    const std::uint8_t* records = bytes_ + c.pos();
    const std::uint8_t* data = records;
    if (compression == "zstd") {
      // A corrupt size must not make us allocate wildly: at most 1 GiB, and at most what
      // zstd's best ratio could give from these bytes; the frame's own size, when it has
      // one, must agree.
      const std::uint64_t most = std::min<std::uint64_t>(1ull << 30, records_size * 4096 + (1u << 20));
      const auto frame_size = ZSTD_getFrameContentSize(records, records_size);
      if (uncompressed_size > most || frame_size == ZSTD_CONTENTSIZE_ERROR ||
          (frame_size != ZSTD_CONTENTSIZE_UNKNOWN && frame_size != uncompressed_size))
        fail(chunk.offset, "chunk: uncompressed size " + std::to_string(uncompressed_size) +
                               " does not fit its zstd data");
      buffer.resize(uncompressed_size);
      if (!dctx) dctx = ZSTD_createDCtx();
      const std::size_t n = ZSTD_decompressDCtx(dctx, buffer.data(), buffer.size(), records, records_size);
      if (ZSTD_isError(n) || n != uncompressed_size)
        fail(chunk.offset, std::string("chunk: zstd decompression failed: ") +
                               (ZSTD_isError(n) ? ZSTD_getErrorName(n) : "wrong size"));
      data = buffer.data();
    } else if (!compression.empty()) {
      fail(chunk.offset, "chunk compression '" + compression + "' is not supported (zstd or none)");
    } else if (records_size != uncompressed_size) {
      fail(chunk.offset, "uncompressed chunk of " + std::to_string(records_size) +
                             " bytes claims " + std::to_string(uncompressed_size));
    }
    if (crc != 0 && crc != crc32(data, uncompressed_size)) fail(chunk.offset, "chunk CRC mismatch");
    // Offsets in its errors count from the start of the uncompressed chunk, and say so.
    const std::string inside = "(offset within the uncompressed chunk at file offset " +
                               std::to_string(chunk.offset) + ") a record";
    Cursor inner(*this, data, 0, uncompressed_size, inside);
    while (!inner.done()) {
      const auto op = inner.get<std::uint8_t>();
      const auto rlen = inner.get<std::uint64_t>();
      try {
        inner.need(rlen);
      } catch (const McapError&) {
        fail(chunk.offset, "a record inside the chunk runs past its end");
      }
      if (op == kMessage) message(data, inner.pos(), rlen, chunk.offset);
      inner.skip(rlen);
    }
  }
}

}  // namespace foothold::runtime::mcap
