#include "trackpick/record/mcap.hpp"

#include <zstd.h>

#include <array>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <iterator>

namespace trackpick::record {
namespace {

constexpr std::array<std::uint8_t, 8> kMagic{0x89, 'M', 'C', 'A', 'P', 0x30, '\r', '\n'};

enum Op : std::uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kAttachment = 0x09,
  kAttachmentIndex = 0x0A,
  kStatistics = 0x0B,
  kMetadata = 0x0C,
  kMetadataIndex = 0x0D,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

// ---- little-endian serialisation
class Out {
 public:
  explicit Out(std::vector<std::uint8_t>& b) : b_(b) {}
  template <typename T>
  void num(T v) {
    for (std::size_t i = 0; i < sizeof(T); ++i)
      b_.push_back(static_cast<std::uint8_t>(static_cast<std::uint64_t>(v) >> (8 * i)));
  }
  void str(const std::string& s) {
    num<std::uint32_t>(static_cast<std::uint32_t>(s.size()));
    b_.insert(b_.end(), s.begin(), s.end());
  }
  void raw(const std::uint8_t* p, std::size_t n) { b_.insert(b_.end(), p, p + n); }
  void str_map(const std::map<std::string, std::string>& m) {
    const std::size_t at = begin_len32();
    for (const auto& [k, v] : m) {
      str(k);
      str(v);
    }
    end_len32(at);
  }
  // opens a record; returns the position of its length field
  std::size_t begin_record(Op op) {
    b_.push_back(op);
    const std::size_t at = b_.size();
    num<std::uint64_t>(0);
    return at;
  }
  void end_record(std::size_t at) {
    const std::uint64_t len = b_.size() - at - 8;
    for (std::size_t i = 0; i < 8; ++i) b_[at + i] = static_cast<std::uint8_t>(len >> (8 * i));
  }
  std::size_t begin_len32() {
    const std::size_t at = b_.size();
    num<std::uint32_t>(0);
    return at;
  }
  void end_len32(std::size_t at) {
    const std::uint32_t len = static_cast<std::uint32_t>(b_.size() - at - 4);
    for (std::size_t i = 0; i < 4; ++i) b_[at + i] = static_cast<std::uint8_t>(len >> (8 * i));
  }

 private:
  std::vector<std::uint8_t>& b_;
};

void put_schema(Out& o, const McapSchema& s) {
  const std::size_t r = o.begin_record(kSchema);
  o.num<std::uint16_t>(s.id);
  o.str(s.name);
  o.str(s.encoding);
  o.str(s.data);  // uint32 length-prefixed bytes
  o.end_record(r);
}

void put_channel(Out& o, const McapChannel& c) {
  const std::size_t r = o.begin_record(kChannel);
  o.num<std::uint16_t>(c.id);
  o.num<std::uint16_t>(c.schema_id);
  o.str(c.topic);
  o.str(c.message_encoding);
  o.str_map(c.metadata);
  o.end_record(r);
}

std::array<std::uint32_t, 256> make_crc_table() {
  std::array<std::uint32_t, 256> t{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1u) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    t[i] = c;
  }
  return t;
}

}  // namespace

std::uint32_t crc32(std::uint32_t crc, const std::uint8_t* data, std::size_t size) noexcept {
  static const std::array<std::uint32_t, 256> table = make_crc_table();
  crc = ~crc;
  for (std::size_t i = 0; i < size; ++i) crc = table[(crc ^ data[i]) & 0xFFu] ^ (crc >> 8);
  return ~crc;
}

// ------------------------------------------------------------------ writer

McapWriter::McapWriter(const std::string& path, McapWriterOptions options)
    : path_(path), options_(std::move(options)) {
  file_ = std::fopen(path.c_str(), "wb");
  if (file_ == nullptr)
    throw McapError("mcap " + path + ": cannot create: " + std::strerror(errno));
  std::vector<std::uint8_t> b(kMagic.begin(), kMagic.end());
  Out o(b);
  const std::size_t r = o.begin_record(kHeader);
  o.str(options_.profile);
  o.str(options_.library);
  o.end_record(r);
  emit(b);
  chunk_.reserve(options_.chunk_size + 4096);
}

McapWriter::~McapWriter() {
  try {
    close();
  } catch (...) {
    // destructor: the file stays without its summary; read_mcap reports it
  }
  if (file_ != nullptr) std::fclose(file_);
}

void McapWriter::emit(const std::vector<std::uint8_t>& bytes) {
  if (bytes.empty()) return;
  if (std::fwrite(bytes.data(), 1, bytes.size(), file_) != bytes.size())
    throw McapError("mcap " + path_ + ": write failed (disk full?)");
  data_crc_ = crc32(data_crc_, bytes.data(), bytes.size());
  offset_ += bytes.size();
}

std::uint16_t McapWriter::add_schema(const std::string& name, const std::string& encoding,
                                     const std::string& data) {
  for (const McapSchema& s : schemas_)
    if (s.name == name && s.encoding == encoding && s.data == data) return s.id;
  McapSchema s{static_cast<std::uint16_t>(schemas_.size() + 1), name, encoding, data};
  schemas_.push_back(std::move(s));
  schema_in_chunk_.push_back(false);
  return schemas_.back().id;
}

std::uint16_t McapWriter::add_channel(std::uint16_t schema_id, const std::string& topic,
                                      const std::string& message_encoding,
                                      const std::map<std::string, std::string>& metadata) {
  if (schema_id > schemas_.size())
    throw McapError("mcap " + path_ + ": channel " + topic + " on unknown schema " +
                    std::to_string(schema_id));
  if (channels_.size() >= 0xFFFF) throw McapError("mcap " + path_ + ": too many channels");
  McapChannel c{static_cast<std::uint16_t>(channels_.size()), schema_id, topic, message_encoding,
                metadata};
  channels_.push_back(std::move(c));
  channel_in_chunk_.push_back(false);
  sequence_.push_back(0);
  return channels_.back().id;
}

void McapWriter::write(std::uint16_t channel_id, std::uint64_t t_ns,
                       std::span<const std::uint8_t> data) {
  if (closed_) throw McapError("mcap " + path_ + ": write after close");
  if (channel_id >= channels_.size())
    throw McapError("mcap " + path_ + ": message on unknown channel " + std::to_string(channel_id));
  Out o(chunk_);
  const McapChannel& c = channels_[channel_id];
  if (c.schema_id != 0 && !schema_in_chunk_[c.schema_id - 1]) {
    put_schema(o, schemas_[c.schema_id - 1]);
    schema_in_chunk_[c.schema_id - 1] = true;
  }
  if (!channel_in_chunk_[channel_id]) {
    put_channel(o, c);
    channel_in_chunk_[channel_id] = true;
  }
  const bool first_in_chunk = chunk_index_.empty();
  chunk_index_[channel_id].emplace_back(t_ns, chunk_.size());
  const std::size_t r = o.begin_record(kMessage);
  o.num<std::uint16_t>(channel_id);
  o.num<std::uint32_t>(sequence_[channel_id]++);
  o.num<std::uint64_t>(t_ns);
  o.num<std::uint64_t>(t_ns);
  o.raw(data.data(), data.size());
  o.end_record(r);
  if (first_in_chunk) {
    chunk_start_ = chunk_end_ = t_ns;
  } else {
    chunk_start_ = std::min(chunk_start_, t_ns);
    chunk_end_ = std::max(chunk_end_, t_ns);
  }
  if (message_count_ == 0) {
    t_min_ = t_max_ = t_ns;
  } else {
    t_min_ = std::min(t_min_, t_ns);
    t_max_ = std::max(t_max_, t_ns);
  }
  ++message_count_;
  ++channel_counts_[channel_id];
  if (chunk_.size() >= options_.chunk_size) flush_chunk();
}

void McapWriter::flush_chunk() {
  if (chunk_.empty()) return;
  const std::uint32_t ucrc = crc32(0, chunk_.data(), chunk_.size());
  std::vector<std::uint8_t> packed;
  std::string compression;
  const std::vector<std::uint8_t>* payload = &chunk_;
  if (options_.compression == McapCompression::zstd) {
    packed.resize(ZSTD_compressBound(chunk_.size()));
    const std::size_t n = ZSTD_compress(packed.data(), packed.size(), chunk_.data(), chunk_.size(),
                                        options_.zstd_level);
    if (ZSTD_isError(n)) throw McapError("mcap " + path_ + ": zstd: " + ZSTD_getErrorName(n));
    packed.resize(n);
    payload = &packed;
    compression = "zstd";
  }
  ChunkIndexEntry ci;
  ci.start = chunk_start_;
  ci.end = chunk_end_;
  ci.offset = offset_;
  ci.compressed = payload->size();
  ci.compression = compression;
  ci.uncompressed = chunk_.size();
  std::vector<std::uint8_t> b;
  b.reserve(payload->size() + 64);
  Out o(b);
  const std::size_t r = o.begin_record(kChunk);
  o.num<std::uint64_t>(chunk_start_);
  o.num<std::uint64_t>(chunk_end_);
  o.num<std::uint64_t>(chunk_.size());
  o.num<std::uint32_t>(ucrc);
  o.str(compression);
  o.num<std::uint64_t>(payload->size());
  o.raw(payload->data(), payload->size());
  o.end_record(r);
  ci.length = b.size();
  // one Message Index per channel of the chunk, right after it
  for (const auto& [id, entries] : chunk_index_) {
    ci.index_offsets[id] = offset_ + b.size();
    const std::size_t m = o.begin_record(kMessageIndex);
    o.num<std::uint16_t>(id);
    const std::size_t arr = o.begin_len32();
    for (const auto& [t, off] : entries) {
      o.num<std::uint64_t>(t);
      o.num<std::uint64_t>(off);
    }
    o.end_len32(arr);
    o.end_record(m);
  }
  ci.index_length = b.size() - ci.length;
  emit(b);
  chunk_indexes_.push_back(std::move(ci));
  chunk_.clear();
  chunk_index_.clear();
  std::fill(schema_in_chunk_.begin(), schema_in_chunk_.end(), false);
  std::fill(channel_in_chunk_.begin(), channel_in_chunk_.end(), false);
}

void McapWriter::close() {
  if (closed_ || file_ == nullptr) return;
  closed_ = true;
  flush_chunk();
  {
    std::vector<std::uint8_t> b;
    Out o(b);
    const std::size_t r = o.begin_record(kDataEnd);
    o.num<std::uint32_t>(data_crc_);
    o.end_record(r);
    emit(b);
  }
  const std::uint64_t summary_start = offset_;
  std::vector<std::uint8_t> s;
  Out o(s);
  struct Group {
    Op op;
    std::uint64_t start, length;
  };
  std::vector<Group> groups;
  auto group = [&](Op op, auto&& body) {
    const std::size_t at = s.size();
    body();
    if (s.size() > at) groups.push_back({op, summary_start + at, s.size() - at});
  };
  group(kSchema, [&] {
    for (const McapSchema& x : schemas_) put_schema(o, x);
  });
  group(kChannel, [&] {
    for (const McapChannel& x : channels_) put_channel(o, x);
  });
  group(kStatistics, [&] {
    const std::size_t r = o.begin_record(kStatistics);
    o.num<std::uint64_t>(message_count_);
    o.num<std::uint16_t>(static_cast<std::uint16_t>(schemas_.size()));
    o.num<std::uint32_t>(static_cast<std::uint32_t>(channels_.size()));
    o.num<std::uint32_t>(0);  // attachments
    o.num<std::uint32_t>(0);  // metadata
    o.num<std::uint32_t>(static_cast<std::uint32_t>(chunk_indexes_.size()));
    o.num<std::uint64_t>(t_min_);
    o.num<std::uint64_t>(t_max_);
    const std::size_t m = o.begin_len32();
    for (const auto& [id, n] : channel_counts_) {
      o.num<std::uint16_t>(id);
      o.num<std::uint64_t>(n);
    }
    o.end_len32(m);
    o.end_record(r);
  });
  group(kChunkIndex, [&] {
    for (const ChunkIndexEntry& c : chunk_indexes_) {
      const std::size_t r = o.begin_record(kChunkIndex);
      o.num<std::uint64_t>(c.start);
      o.num<std::uint64_t>(c.end);
      o.num<std::uint64_t>(c.offset);
      o.num<std::uint64_t>(c.length);
      const std::size_t m = o.begin_len32();
      for (const auto& [id, off] : c.index_offsets) {
        o.num<std::uint16_t>(id);
        o.num<std::uint64_t>(off);
      }
      o.end_len32(m);
      o.num<std::uint64_t>(c.index_length);
      o.str(c.compression);
      o.num<std::uint64_t>(c.compressed);
      o.num<std::uint64_t>(c.uncompressed);
      o.end_record(r);
    }
  });
  const std::uint64_t summary_offset_start = summary_start + s.size();
  for (const Group& g : groups) {
    const std::size_t r = o.begin_record(kSummaryOffset);
    o.num<std::uint8_t>(g.op);
    o.num<std::uint64_t>(g.start);
    o.num<std::uint64_t>(g.length);
    o.end_record(r);
  }
  // the Footer's length is known (20): the summary CRC covers it, up to the CRC field
  o.num<std::uint8_t>(kFooter);
  o.num<std::uint64_t>(20);
  o.num<std::uint64_t>(summary_start);
  o.num<std::uint64_t>(summary_offset_start);
  o.num<std::uint32_t>(crc32(0, s.data(), s.size()));
  s.insert(s.end(), kMagic.begin(), kMagic.end());
  emit(s);
  if (std::fflush(file_) != 0) throw McapError("mcap " + path_ + ": flush failed (disk full?)");
}

// ------------------------------------------------------------------ reader
namespace {

class In {
 public:
  In(const std::uint8_t* p, std::size_t n, std::string where)
      : p_(p), n_(n), where_(std::move(where)) {}
  template <typename T>
  T num() {
    need(sizeof(T));
    std::uint64_t v = 0;
    for (std::size_t i = 0; i < sizeof(T); ++i)
      v |= static_cast<std::uint64_t>(p_[at_ + i]) << (8 * i);
    at_ += sizeof(T);
    return static_cast<T>(v);
  }
  std::string str() {
    const std::uint32_t n = num<std::uint32_t>();
    need(n);
    std::string s(reinterpret_cast<const char*>(p_ + at_), n);
    at_ += n;
    return s;
  }
  std::map<std::string, std::string> str_map() {
    const std::uint32_t n = num<std::uint32_t>();
    need(n);
    In sub(p_ + at_, n, where_);
    at_ += n;
    std::map<std::string, std::string> m;
    while (!sub.done()) {
      std::string k = sub.str();
      m[k] = sub.str();
    }
    return m;
  }
  std::span<const std::uint8_t> bytes(std::size_t n) {
    need(n);
    std::span<const std::uint8_t> s(p_ + at_, n);
    at_ += n;
    return s;
  }
  std::span<const std::uint8_t> rest() { return bytes(n_ - at_); }
  bool done() const { return at_ >= n_; }
  std::size_t pos() const { return at_; }

 private:
  void need(std::size_t k) const {
    if (k > n_ - at_)
      throw McapError(where_ + ": record content truncated (field runs past its end)");
  }
  const std::uint8_t* p_;
  std::size_t n_;
  std::size_t at_ = 0;
  std::string where_;
};

const char* op_name(std::uint8_t op) {
  switch (op) {
    case kHeader:
      return "Header";
    case kFooter:
      return "Footer";
    case kSchema:
      return "Schema";
    case kChannel:
      return "Channel";
    case kMessage:
      return "Message";
    case kChunk:
      return "Chunk";
    case kMessageIndex:
      return "Message Index";
    case kChunkIndex:
      return "Chunk Index";
    case kStatistics:
      return "Statistics";
    case kSummaryOffset:
      return "Summary Offset";
    case kDataEnd:
      return "Data End";
    default:
      return "record";
  }
}

// A file read at given offsets, in sequence where the reader goes front to back (one open stream,
// a seek only where the position changes).
class McapFileReader {
 public:
  explicit McapFileReader(const std::string& path) : in_(path, std::ios::binary) {
    if (!in_) throw McapError("mcap " + path + ": cannot open");
    in_.seekg(0, std::ios::end);
    size_ = static_cast<std::uint64_t>(in_.tellg());
    in_.seekg(0);
  }
  std::uint64_t size() const noexcept { return size_; }
  bool read_at(std::uint64_t pos, std::uint8_t* dst, std::uint64_t n) {
    if (pos > size_ || n > size_ - pos) return false;
    if (pos != pos_) {
      in_.clear();
      in_.seekg(static_cast<std::streamoff>(pos));
    }
    in_.read(reinterpret_cast<char*>(dst), static_cast<std::streamsize>(n));
    pos_ = pos + n;
    if (!in_) {
      pos_ = ~std::uint64_t{0};
      return false;
    }
    return true;
  }
  /// CRC-32 of `n` bytes from `pos` (0 when they cannot be read), in pieces of 1 MiB.
  std::uint32_t crc32_of(std::uint64_t pos, std::uint64_t n) {
    std::vector<std::uint8_t> piece(std::min<std::uint64_t>(n, 1 << 20));
    std::uint32_t crc = 0;
    while (n > 0) {
      const std::uint64_t k = std::min<std::uint64_t>(n, piece.size());
      if (!read_at(pos, piece.data(), k)) return 0;
      crc = crc32(crc, piece.data(), k);
      pos += k;
      n -= k;
    }
    return crc;
  }

 private:
  std::ifstream in_;
  std::uint64_t size_ = 0, pos_ = 0;
};

}  // namespace

McapFileInfo read_mcap(const std::string& path,
                       const std::function<void(const McapMessage&)>& on_message) {
  // the file is read record by record (a chunk at a time), never whole: a long run's
  // recording is gigabytes
  McapFileReader f(path);
  McapFileInfo info;
  info.file_bytes = f.size();
  auto fail = [&](std::uint64_t at, const std::string& what) {
    return McapError("mcap " + path + ": at byte " + std::to_string(at) + ": " + what);
  };
  {
    std::array<std::uint8_t, 8> magic{};
    if (f.size() < 8 || !f.read_at(0, magic.data(), 8) ||
        !std::equal(kMagic.begin(), kMagic.end(), magic.begin()))
      throw fail(0, "not an MCAP file (bad leading magic)");
    if (f.size() < 16 + 9 || !f.read_at(f.size() - 8, magic.data(), 8) ||
        !std::equal(kMagic.begin(), kMagic.end(), magic.begin()))
      throw fail(f.size(), "no trailing magic: the file is truncated (writer did not finish)");
  }

  std::map<std::uint16_t, std::uint64_t> stat_counts;
  // the previous chunk's records, for checking its Message Index records
  std::vector<std::uint8_t> last_chunk;
  std::uint64_t last_chunk_at = 0;

  auto define_schema = [&](McapSchema s, std::uint64_t at) {
    auto it = info.schemas.find(s.id);
    if (s.id == 0) throw fail(at, "Schema with the reserved id 0");
    if (it != info.schemas.end() && (it->second.name != s.name || it->second.data != s.data))
      throw fail(at, "Schema " + std::to_string(s.id) + " redefined differently");
    info.schemas[s.id] = std::move(s);
  };
  auto define_channel = [&](McapChannel c, std::uint64_t at) {
    if (c.schema_id != 0 && !info.schemas.count(c.schema_id))
      throw fail(at, "Channel " + c.topic + " refers to Schema " + std::to_string(c.schema_id) +
                         " not defined before it");
    auto it = info.channels.find(c.id);
    if (it != info.channels.end() &&
        (it->second.topic != c.topic || it->second.schema_id != c.schema_id))
      throw fail(at, "Channel " + std::to_string(c.id) + " redefined differently");
    info.channels[c.id] = std::move(c);
  };
  auto message = [&](In& r, std::uint64_t at) {
    McapMessage m;
    const std::uint16_t cid = r.num<std::uint16_t>();
    m.sequence = r.num<std::uint32_t>();
    m.log_time = r.num<std::uint64_t>();
    m.publish_time = r.num<std::uint64_t>();
    m.data = r.rest();
    auto it = info.channels.find(cid);
    if (it == info.channels.end())
      throw fail(at, "Message on Channel " + std::to_string(cid) + " not defined before it");
    m.channel = &it->second;
    if (m.channel->schema_id != 0) m.schema = &info.schemas.at(m.channel->schema_id);
    if (info.messages == 0 || m.log_time < info.t_start) info.t_start = m.log_time;
    if (info.messages == 0 || m.log_time > info.t_end) info.t_end = m.log_time;
    ++info.messages;
    ++info.message_counts[cid];
    if (on_message) on_message(m);
  };
  auto read_schema = [](In& r) {
    McapSchema s;
    s.id = r.num<std::uint16_t>();
    s.name = r.str();
    s.encoding = r.str();
    s.data = r.str();
    return s;
  };
  auto read_channel = [](In& r) {
    McapChannel c;
    c.id = r.num<std::uint16_t>();
    c.schema_id = r.num<std::uint16_t>();
    c.topic = r.str();
    c.message_encoding = r.str();
    c.metadata = r.str_map();
    return c;
  };

  std::uint64_t at = 8;
  const std::uint64_t end = f.size() - 8;
  bool first = true, footer = false, in_summary = false, data_end = false;
  std::vector<std::uint8_t> body;  // the current record's body
  while (at < end) {
    if (footer) throw fail(at, "records after the Footer");
    if (end - at < 9) throw fail(at, "record header truncated");
    std::array<std::uint8_t, 9> head{};
    if (!f.read_at(at, head.data(), head.size())) throw fail(at, "cannot read the record header");
    const std::uint8_t op = head[0];
    std::uint64_t len = 0;
    for (int i = 0; i < 8; ++i) len |= static_cast<std::uint64_t>(head[1 + i]) << (8 * i);
    if (len > end - at - 9)
      throw fail(at, std::string(op_name(op)) + " record length " + std::to_string(len) +
                         " runs past the end of the file");
    body.resize(len);
    if (!f.read_at(at + 9, body.data(), len)) throw fail(at, "cannot read the record");
    const std::string where =
        "mcap " + path + ": " + op_name(op) + " at byte " + std::to_string(at);
    In r(body.data(), len, where);
    if (first && op != kHeader) throw fail(at, "the first record is not a Header");
    switch (op) {
      case kHeader:
        if (!first) throw fail(at, "a second Header");
        info.profile = r.str();
        info.library = r.str();
        break;
      case kSchema:
        define_schema(read_schema(r), at);
        break;
      case kChannel:
        define_channel(read_channel(r), at);
        break;
      case kMessage:
        if (in_summary) throw fail(at, "Message in the summary section");
        message(r, at);
        break;
      case kChunk: {
        if (in_summary) throw fail(at, "Chunk in the summary section");
        r.num<std::uint64_t>();  // message start time
        r.num<std::uint64_t>();  // message end time
        const std::uint64_t usize = r.num<std::uint64_t>();
        const std::uint32_t ucrc = r.num<std::uint32_t>();
        const std::string compression = r.str();
        const std::uint64_t csize = r.num<std::uint64_t>();
        const std::span<const std::uint8_t> payload = r.bytes(csize);
        std::vector<std::uint8_t> records;
        if (compression.empty()) {
          records.assign(payload.begin(), payload.end());
        } else if (compression == "zstd") {
          // a zstd block of at most 128 KiB takes at least 4 bytes (an RLE block), so no
          // payload expands by more than 32768 times: a larger claim is refused before the
          // buffer is allocated (a 40-byte chunk claimed 4 GiB)
          if (usize > (std::uint64_t{1} << 32) || usize > payload.size() * 32768 + 131072)
            throw fail(at, "Chunk uncompressed size implausible");
          records.resize(usize);
          const std::size_t n =
              ZSTD_decompress(records.data(), records.size(), payload.data(), payload.size());
          if (ZSTD_isError(n))
            throw fail(
                at, std::string("Chunk does not decompress (zstd: ") + ZSTD_getErrorName(n) + ")");
          records.resize(n);
        } else {
          throw fail(at, "Chunk compression \"" + compression + "\" is not supported (zstd, none)");
        }
        if (records.size() != usize)
          throw fail(at, "Chunk decompresses to " + std::to_string(records.size()) +
                             " bytes, its header says " + std::to_string(usize));
        if (ucrc != 0 && crc32(0, records.data(), records.size()) != ucrc)
          throw fail(at, "Chunk CRC mismatch (corrupt contents)");
        std::size_t k = 0;
        while (k < records.size()) {
          if (records.size() - k < 9) throw fail(at, "Chunk: inner record header truncated");
          const std::uint8_t iop = records[k];
          std::uint64_t ilen = 0;
          for (int i = 0; i < 8; ++i)
            ilen |= static_cast<std::uint64_t>(records[k + 1 + i]) << (8 * i);
          if (ilen > records.size() - k - 9)
            throw fail(at, std::string("Chunk: inner ") + op_name(iop) + " runs past the chunk");
          In ir(records.data() + k + 9, ilen, where + ": inner " + op_name(iop));
          if (iop == kSchema)
            define_schema(read_schema(ir), at);
          else if (iop == kChannel)
            define_channel(read_channel(ir), at);
          else if (iop == kMessage)
            message(ir, at);
          else if (iop == kHeader || iop == kFooter || iop == kChunk || iop == kDataEnd)
            throw fail(at, std::string("Chunk holds a ") + op_name(iop) + " record");
          k += 9 + ilen;
        }
        last_chunk = std::move(records);
        last_chunk_at = at;
        ++info.chunks;
        break;
      }
      case kMessageIndex: {
        if (last_chunk_at == 0) throw fail(at, "Message Index without a Chunk before it");
        const std::uint16_t cid = r.num<std::uint16_t>();
        const std::uint32_t n = r.num<std::uint32_t>();
        if (n % 16 != 0) throw fail(at, "Message Index entries are not 16 bytes each");
        for (std::uint32_t i = 0; i < n / 16; ++i) {
          const std::uint64_t t = r.num<std::uint64_t>();
          const std::uint64_t off = r.num<std::uint64_t>();
          // (compared without the sum: an offset near 2^64 would wrap it past the check)
          bool ok = off < last_chunk.size() && last_chunk.size() - off >= 9 + 14 &&
                    last_chunk[off] == kMessage;
          if (ok) {
            In m(last_chunk.data() + off + 9, last_chunk.size() - off - 9, where);
            const std::uint16_t mid = m.num<std::uint16_t>();
            (void)m.num<std::uint32_t>();  // sequence
            ok = mid == cid && m.num<std::uint64_t>() == t;
          }
          if (!ok)
            throw fail(at, "Message Index entry " + std::to_string(i) + " of channel " +
                               std::to_string(cid) + " does not point at its message");
        }
        break;
      }
      case kDataEnd:
        data_end = true;
        in_summary = true;
        break;
      case kStatistics: {
        info.has_statistics = true;
        info.statistics_messages = r.num<std::uint64_t>();
        r.num<std::uint16_t>();
        r.num<std::uint32_t>();
        r.num<std::uint32_t>();
        r.num<std::uint32_t>();
        r.num<std::uint32_t>();
        r.num<std::uint64_t>();
        r.num<std::uint64_t>();
        const std::uint32_t n = r.num<std::uint32_t>();
        for (std::uint32_t i = 0; i < n / 10; ++i) {
          const std::uint16_t cid = r.num<std::uint16_t>();
          stat_counts[cid] = r.num<std::uint64_t>();
        }
        break;
      }
      case kFooter: {
        const std::uint64_t summary_start = r.num<std::uint64_t>();
        r.num<std::uint64_t>();
        const std::uint32_t summary_crc = r.num<std::uint32_t>();
        if (summary_start != 0 && summary_start >= at)
          throw fail(at, "Footer summary start points past the Footer");
        // CRC of the summary through the Footer's fields before the CRC
        if (summary_start != 0 && summary_crc != 0 &&
            f.crc32_of(summary_start, at + 1 + 8 + 16 - summary_start) != summary_crc)
          throw fail(at, "summary CRC mismatch (corrupt summary section)");
        info.has_summary = summary_start != 0;
        footer = true;
        break;
      }
      default:
        break;  // the other records (attachments, metadata, indexes) are not needed here
    }
    first = false;
    at += 9 + len;
  }
  if (!footer) throw fail(end, "no Footer before the trailing magic");
  if (!data_end) throw fail(end, "no Data End record");
  if (info.has_statistics) {
    if (info.statistics_messages != info.messages)
      throw fail(end, "Statistics say " + std::to_string(info.statistics_messages) +
                          " messages, the file holds " + std::to_string(info.messages));
    for (const auto& [cid, n] : stat_counts)
      if (info.message_counts[cid] != n)
        throw fail(end, "Statistics count for channel " + std::to_string(cid) + " is wrong");
  }
  return info;
}

}  // namespace trackpick::record
