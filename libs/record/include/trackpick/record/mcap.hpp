#pragma once
/// @file MCAP (https://mcap.dev/spec, major version 0) writer and reader.
///
/// The writer produces an indexed file: Header, a data section of chunks (zstd-compressed, each
/// followed by its Message Index records), Data End, a summary section (Schema, Channel,
/// Statistics, Chunk Index records), the Summary Offset section and the Footer. Schemas and
/// channels are written into the chunk where they are first used as well as into the summary,
/// so a streaming reader and an indexed reader both find them. CRCs (chunk contents, data
/// section, summary) are CRC-32 (ISO-HDLC), as the spec says.
///
/// The reader walks the file front to back, checks every record's framing, decompresses and
/// CRC-checks each chunk, and refuses a malformed file with an McapError naming the offset and
/// the problem. It is the `trackpick log` side and the tests' cross-check; the recording is
/// also validated by an independent reader (tests/record/node).
#include <cstdint>
#include <cstdio>
#include <functional>
#include <map>
#include <span>
#include <string>
#include <vector>

#include "trackpick/common/error.hpp"

namespace trackpick::record {

/// A malformed or unreadable MCAP file: the message names the file, the offset and the problem.
class McapError : public Error {
 public:
  using Error::Error;
};

struct McapSchema {
  std::uint16_t id = 0;
  std::string name;
  std::string encoding;  ///< "jsonschema", "ros2msg", "protobuf", ...
  std::string data;
};

struct McapChannel {
  std::uint16_t id = 0;
  std::uint16_t schema_id = 0;
  std::string topic;
  std::string message_encoding;  ///< "json", "cdr", "protobuf", ...
  std::map<std::string, std::string> metadata;
};

/// Chunk compression of the writer.
enum class McapCompression { none, zstd };

struct McapWriterOptions {
  std::string profile;                ///< header profile ("" = none, "ros2", ...)
  std::string library = "trackpick";  ///< header library
  McapCompression compression = McapCompression::zstd;
  std::size_t chunk_size = 1u << 20;  ///< uncompressed bytes per chunk before it is closed
  int zstd_level = 3;
};

/// Writes one MCAP file. Not thread-safe: one writer thread owns it.
class McapWriter {
 public:
  /// Create `path` and write the magic and the Header. @throws McapError naming the file.
  McapWriter(const std::string& path, McapWriterOptions options = {});
  ~McapWriter();
  McapWriter(const McapWriter&) = delete;
  McapWriter& operator=(const McapWriter&) = delete;

  /// Register a schema; returns its id (1, 2, ...). Same name+encoding+data: the same id.
  std::uint16_t add_schema(const std::string& name, const std::string& encoding,
                           const std::string& data);
  /// Register a channel on a schema (0 = schemaless); returns its id (0, 1, ...).
  std::uint16_t add_channel(std::uint16_t schema_id, const std::string& topic,
                            const std::string& message_encoding,
                            const std::map<std::string, std::string>& metadata = {});
  /// Append a message; log and publish time `t_ns`. @throws McapError on an unknown channel
  /// or a failed write.
  void write(std::uint16_t channel_id, std::uint64_t t_ns, std::span<const std::uint8_t> data);

  /// Flush the open chunk and write the summary, footer and closing magic (idempotent).
  /// @throws McapError when a write failed.
  void close();

  const std::string& path() const noexcept { return path_; }
  std::uint64_t message_count() const noexcept { return message_count_; }
  /// Bytes written to the file so far (closed chunks and records).
  std::uint64_t bytes_written() const noexcept { return offset_; }

 private:
  struct ChunkIndexEntry {
    std::uint64_t start = 0, end = 0, offset = 0, length = 0, index_length = 0;
    std::map<std::uint16_t, std::uint64_t> index_offsets;
    std::uint64_t compressed = 0, uncompressed = 0;
    std::string compression;
  };
  void flush_chunk();
  void emit(const std::vector<std::uint8_t>& bytes);

  std::string path_;
  McapWriterOptions options_;
  std::FILE* file_ = nullptr;
  std::uint64_t offset_ = 0;
  std::uint32_t data_crc_ = 0;  ///< running CRC of everything written before Data End
  std::vector<McapSchema> schemas_;
  std::vector<McapChannel> channels_;
  std::vector<bool> schema_in_chunk_, channel_in_chunk_;
  std::vector<std::uint32_t> sequence_;
  std::map<std::uint16_t, std::uint64_t> channel_counts_;
  // open chunk
  std::vector<std::uint8_t> chunk_;
  std::map<std::uint16_t, std::vector<std::pair<std::uint64_t, std::uint64_t>>> chunk_index_;
  std::uint64_t chunk_start_ = 0, chunk_end_ = 0;
  std::vector<ChunkIndexEntry> chunk_indexes_;
  std::uint64_t message_count_ = 0, t_min_ = 0, t_max_ = 0;
  bool closed_ = false;
};

/// One message as the reader hands it out.
struct McapMessage {
  const McapChannel* channel = nullptr;
  const McapSchema* schema = nullptr;  ///< nullptr for a schemaless channel
  std::uint32_t sequence = 0;
  std::uint64_t log_time = 0;
  std::uint64_t publish_time = 0;
  std::span<const std::uint8_t> data;
};

/// What a file holds, from reading it through.
struct McapFileInfo {
  std::string profile, library;
  std::map<std::uint16_t, McapSchema> schemas;
  std::map<std::uint16_t, McapChannel> channels;
  std::map<std::uint16_t, std::uint64_t> message_counts;  ///< per channel id
  std::uint64_t messages = 0, chunks = 0;
  std::uint64_t t_start = 0, t_end = 0;  ///< log times of the first and last message [ns]
  bool has_summary = false;
  bool has_statistics = false;
  std::uint64_t statistics_messages = 0;  ///< message count the Statistics record states
  std::uint64_t file_bytes = 0;
};

/// Read `path` front to back, calling `on_message` (when given) for every message in file
/// order. Checks: magics, record framing, Header first and Footer last, chunk compression and
/// CRC, message channels and schemas defined before use, message index offsets, the summary's
/// Statistics against the messages read. @throws McapError naming the file, offset and problem.
McapFileInfo read_mcap(const std::string& path,
                       const std::function<void(const McapMessage&)>& on_message = {});

/// CRC-32 (ISO-HDLC, as zlib's crc32) continuing from `crc`.
std::uint32_t crc32(std::uint32_t crc, const std::uint8_t* data, std::size_t size) noexcept;

}  // namespace trackpick::record
