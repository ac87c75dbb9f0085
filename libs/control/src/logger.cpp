#include "trackpick/control/logger.hpp"

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <fstream>

#include "trackpick/common/error.hpp"

namespace trackpick::control {
namespace {

constexpr char kMagic[8] = {'T', 'P', 'L', 'O', 'G', '\0', 'v', '1'};
constexpr char kTrailerMagic[8] = {'T', 'P', 'L', 'O', 'G', 'E', 'N', 'D'};
constexpr std::size_t kNameLen = 24;
constexpr std::size_t kFieldBytes = kNameLen + 12;
constexpr std::size_t kFixedHeader = 8 + 16;
constexpr std::size_t kTrailerBytes = 8 + 24;
constexpr std::size_t kBatch = 1024;

template <typename T>
void put(std::vector<unsigned char>& out, const T& v) {
  const std::size_t at = out.size();
  out.resize(at + sizeof(T));
  std::memcpy(out.data() + at, &v, sizeof(T));
}

template <typename T>
T get(const unsigned char* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  return v;
}

}  // namespace

Logger::Logger(const std::string& path)
    : path_(path), ring_(std::make_unique<Ring>()), batch_(kBatch) {
  file_ = std::fopen(path.c_str(), "wb");
  if (file_ == nullptr) {
    throw Error("log file " + path + ": cannot create: " + std::strerror(errno));
  }
  std::vector<unsigned char> h;
  h.reserve(kFixedHeader + kLogFields.size() * kFieldBytes);
  h.insert(h.end(), kMagic, kMagic + 8);
  put<std::uint32_t>(h, kLogFormatVersion);
  put<std::uint32_t>(h, kDof);
  put<std::uint32_t>(h, sizeof(LogRecord));
  put<std::uint32_t>(h, static_cast<std::uint32_t>(kLogFields.size()));
  for (const FieldInfo& f : kLogFields) {
    char name[kNameLen] = {};
    std::strncpy(name, f.name, kNameLen - 1);
    h.insert(h.end(), name, name + kNameLen);
    put<std::uint32_t>(h, static_cast<std::uint32_t>(f.type));
    put<std::uint32_t>(h, f.count);
    put<std::uint32_t>(h, f.offset);
  }
  if (std::fwrite(h.data(), 1, h.size(), file_) != h.size()) {
    std::fclose(file_);
    file_ = nullptr;
    throw Error("log file " + path + ": cannot write the header");
  }
}

Logger::~Logger() {
  try {
    stop();
  } catch (...) {
    // destructor: the trailer could not be written; nothing more to do
  }
  if (file_ != nullptr) std::fclose(file_);
}

void Logger::start() {
  if (thread_.joinable() || closed_) return;
  stop_.store(false);
  thread_ = std::thread([this] { thread_main(); });
}

void Logger::stop() {
  if (closed_) return;
  stop_.store(true, std::memory_order_release);
  if (thread_.joinable()) thread_.join();
  while (drain_once() > 0) {
  }
  closed_ = true;
  if (sink_ != nullptr) sink_->on_stop();
  write_trailer();
  if (write_failed_.load()) throw Error("log file " + path_ + ": write failed (disk full?)");
}

std::size_t Logger::drain_once() {
  std::size_t n = 0;
  while (n < batch_.size() && ring_->pop(batch_[n])) {
    const std::uint64_t seq = batch_[n].seq;
    if (have_seq_ && seq != expected_seq_) {
      gaps_.fetch_add(seq > expected_seq_ ? seq - expected_seq_ : 1, std::memory_order_relaxed);
    }
    expected_seq_ = seq + 1;
    have_seq_ = true;
    ++n;
  }
  if (n > 0) {
    const std::size_t w = std::fwrite(batch_.data(), sizeof(LogRecord), n, file_);
    written_.fetch_add(w, std::memory_order_relaxed);
    if (w != n) write_failed_.store(true, std::memory_order_relaxed);
    if (sink_ != nullptr) sink_->on_records(batch_.data(), n);
  }
  return n;
}

void Logger::thread_main() {
  while (!stop_.load(std::memory_order_acquire)) {
    if (drain_once() == 0) std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
}

void Logger::write_trailer() {
  std::vector<unsigned char> t;
  t.insert(t.end(), kTrailerMagic, kTrailerMagic + 8);
  put<std::uint64_t>(t, written());
  // records still refused after the final drain are lost too
  put<std::uint64_t>(t, dropped());
  put<std::uint64_t>(t, sequence_gaps());
  const bool ok = std::fwrite(t.data(), 1, t.size(), file_) == t.size();
  const bool flushed = std::fflush(file_) == 0;
  if (!ok || !flushed) throw Error("log file " + path_ + ": cannot write the trailer");
}

LogFileInfo read_log(const std::string& path,
                     const std::function<void(const unsigned char*)>& on_record) {
  // read in pieces: a shift's log (several GB at 440 bytes per 1 ms cycle) never sits in memory
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error("log file " + path + ": cannot open");
  auto fail = [&](const std::string& what) -> Error {
    return Error("log file " + path + ": " + what);
  };
  in.seekg(0, std::ios::end);
  const std::streamoff end_pos = in.tellg();
  if (end_pos < 0) throw fail("cannot read its size");
  const auto file_size = static_cast<std::uint64_t>(end_pos);
  auto read_at = [&](std::uint64_t at, unsigned char* to, std::size_t n) {
    in.clear();
    in.seekg(static_cast<std::streamoff>(at));
    in.read(reinterpret_cast<char*>(to), static_cast<std::streamsize>(n));
    if (!in || static_cast<std::size_t>(in.gcount()) != n)
      throw fail("read failed at byte " + std::to_string(at));
  };
  unsigned char fixed[kFixedHeader] = {};
  if (file_size < kFixedHeader) throw fail("not a trackpick log (bad magic)");
  read_at(0, fixed, kFixedHeader);
  if (std::memcmp(fixed, kMagic, 8) != 0) throw fail("not a trackpick log (bad magic)");
  LogFileInfo info;
  info.version = get<std::uint32_t>(&fixed[8]);
  info.dof = get<std::uint32_t>(&fixed[12]);
  info.record_size = get<std::uint32_t>(&fixed[16]);
  const std::uint32_t nfields = get<std::uint32_t>(&fixed[20]);
  if (info.version != kLogFormatVersion) {
    throw fail("format version " + std::to_string(info.version) + " unsupported (expected " +
               std::to_string(kLogFormatVersion) + ")");
  }
  if (nfields == 0 || nfields > 256)
    throw fail("field count " + std::to_string(nfields) + " invalid");
  // every loop below is bounded by the record size, and the record size by the file: a record
  // of 0 bytes would divide by zero, one larger than the file cannot hold a record
  if (info.record_size == 0 || info.record_size > file_size)
    throw fail("record size " + std::to_string(info.record_size) + " invalid");
  const std::size_t header = kFixedHeader + nfields * kFieldBytes;
  if (file_size < header) throw fail("header truncated");
  std::vector<unsigned char> fields(nfields * kFieldBytes);
  read_at(kFixedHeader, fields.data(), fields.size());
  info.field_names.reserve(nfields);
  for (std::uint32_t i = 0; i < nfields; ++i) {
    const unsigned char* p = &fields[i * kFieldBytes];
    char name[kNameLen + 1] = {};
    std::memcpy(name, p, kNameLen);
    info.field_names.emplace_back(name);
    const auto type = static_cast<FieldType>(get<std::uint32_t>(p + kNameLen));
    const std::uint32_t count = get<std::uint32_t>(p + kNameLen + 4);
    const std::uint32_t offset = get<std::uint32_t>(p + kNameLen + 8);
    if (type != FieldType::f64 && type != FieldType::i64 && type != FieldType::u64 &&
        type != FieldType::u32 && type != FieldType::i32) {
      throw fail("field '" + info.field_names.back() + "' has an unknown type code");
    }
    // in 64 bits: count * size wraps in 32 (a count of 2^29 + 1 doubles "fits" a 32-byte
    // record), and the CSV writer loops over count elements per record
    const std::uint64_t end = std::uint64_t{offset} + std::uint64_t{count} * field_type_size(type);
    if (count == 0 || end > info.record_size) {
      throw fail("field '" + info.field_names.back() + "' lies outside the record");
    }
    info.fields.push_back(FieldInfo{nullptr, type, count, offset});
  }
  for (std::uint32_t i = 0; i < nfields; ++i) info.fields[i].name = info.field_names[i].c_str();

  std::uint64_t body = file_size - header;
  if (body >= kTrailerBytes && (body - kTrailerBytes) % info.record_size == 0) {
    unsigned char t[kTrailerBytes] = {};
    read_at(file_size - kTrailerBytes, t, kTrailerBytes);
    if (std::memcmp(t, kTrailerMagic, 8) == 0) {
      info.has_trailer = true;
      info.trailer_records = get<std::uint64_t>(t + 8);
      info.dropped = get<std::uint64_t>(t + 16);
      info.sequence_gaps = get<std::uint64_t>(t + 24);
      body -= kTrailerBytes;
    }
  }
  if (body % info.record_size != 0) {
    throw fail("truncated: " + std::to_string(body % info.record_size) +
               " bytes of a partial record at the end");
  }
  info.records = body / info.record_size;
  if (info.has_trailer && info.trailer_records != info.records) {
    throw fail("trailer says " + std::to_string(info.trailer_records) + " records, file holds " +
               std::to_string(info.records));
  }
  if (on_record && info.records > 0) {
    // about 1 MB per read
    const std::uint64_t per_read = std::max<std::uint64_t>(1, (1u << 20) / info.record_size);
    std::vector<unsigned char> buf;
    for (std::uint64_t i = 0; i < info.records; i += per_read) {
      const std::uint64_t n = std::min(per_read, info.records - i);
      buf.resize(n * info.record_size);
      read_at(header + i * info.record_size, buf.data(), buf.size());
      for (std::uint64_t k = 0; k < n; ++k) on_record(&buf[k * info.record_size]);
    }
  }
  return info;
}

LogFileInfo log_to_csv(const std::string& in_path, const std::string& out_path) {
  LogFileInfo probe = read_log(in_path);
  std::FILE* out = std::fopen(out_path.c_str(), "w");
  if (out == nullptr)
    throw Error("csv file " + out_path + ": cannot create: " + std::strerror(errno));
  bool first = true;
  for (const FieldInfo& f : probe.fields) {
    for (std::uint32_t k = 0; k < f.count; ++k) {
      std::fprintf(out, "%s%s", first ? "" : ",", f.name);
      if (f.count > 1) std::fprintf(out, "%u", k);
      first = false;
    }
  }
  std::fprintf(out, "\n");
  const std::vector<FieldInfo> fields = probe.fields;
  LogFileInfo info = read_log(in_path, [&](const unsigned char* rec) {
    bool first_col = true;
    for (const FieldInfo& f : fields) {
      for (std::uint32_t k = 0; k < f.count; ++k) {
        const unsigned char* p = rec + f.offset + k * field_type_size(f.type);
        const char* sep = first_col ? "" : ",";
        first_col = false;
        switch (f.type) {
          case FieldType::f64:
            std::fprintf(out, "%s%.17g", sep, get<double>(p));
            break;
          case FieldType::i64:
            std::fprintf(out, "%s%lld", sep, static_cast<long long>(get<std::int64_t>(p)));
            break;
          case FieldType::u64:
            std::fprintf(out, "%s%llu", sep,
                         static_cast<unsigned long long>(get<std::uint64_t>(p)));
            break;
          case FieldType::u32:
            std::fprintf(out, "%s%u", sep, get<std::uint32_t>(p));
            break;
          case FieldType::i32:
            std::fprintf(out, "%s%d", sep, get<std::int32_t>(p));
            break;
        }
      }
    }
    std::fprintf(out, "\n");
  });
  const bool ok = std::fclose(out) == 0;
  if (!ok) throw Error("csv file " + out_path + ": write failed");
  return info;
}

LogRecord decode_record(const unsigned char* bytes) noexcept {
  LogRecord r;
  std::memcpy(&r, bytes, sizeof(LogRecord));
  return r;
}

}  // namespace trackpick::control
