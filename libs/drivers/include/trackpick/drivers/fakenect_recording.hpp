#pragma once
/// @file Writes RGB-D frames as a recording in libfreenect's replay ("fakenect") dump format, so
/// the real library can play them back to the Kinect driver: a directory with INDEX.txt (one
/// file name a line, in playback order) and per frame a depth file `d-<time>-<ticks>.pgm` and
/// an RGB file `r-<time>-<ticks>.ppm`, where <time> is the recording time [s] (playback keeps
/// the gaps between records) and <ticks> the device timestamp handed to the frame callbacks.
/// A depth file is the one-line header "P5 640 480 65535" and 640 x 480 raw 11-bit values
/// (uint16, little-endian); an RGB file the header "P6 640 480 255" and 640 x 480 x 3 bytes.
#include <cstdint>
#include <cstdio>
#include <deque>
#include <span>
#include <string>

#include "trackpick/hal/camera.hpp"

namespace trackpick::drivers {

class FakenectRecorder {
 public:
  /// Creates `directory` (and parents) and a new INDEX.txt in it. @throws Error on I/O errors.
  explicit FakenectRecorder(std::string directory);
  /// A live recording for a replay that runs while it is written: INDEX.txt is a named pipe
  /// (FIFO). libfreenect's replay library reads the index one line per frame with stdio as it
  /// plays (it never reads ahead, and blocks on the pipe until the next line comes); a file
  /// would end the replay the first time the reader caught up with the writer. Each line is
  /// written in one write() after its frame file is complete. Blocks until the replay opened
  /// the pipe. With `keep_frames` > 0 only the newest that many frames stay on disk.
  /// @throws Error on I/O errors.
  static FakenectRecorder live(std::string directory, int keep_frames);
  FakenectRecorder(FakenectRecorder&& other) noexcept;
  ~FakenectRecorder();
  FakenectRecorder(const FakenectRecorder&) = delete;
  FakenectRecorder& operator=(const FakenectRecorder&) = delete;

  /// Append one frame: depth [m] (0 = none) converted to raw values, then the RGB image.
  /// @throws Error unless both images are 640 x 480, or on I/O errors.
  void add(const hal::RgbdFrame& frame, double record_time_s, std::uint32_t device_ticks);
  /// Append raw depth values as they are (no check: lets tests record malformed frames).
  void add_raw(const hal::RgbImage& rgb, std::span<const std::uint16_t> raw_depth,
               double record_time_s, std::uint32_t device_ticks);
  /// Flush INDEX.txt (also done by the destructor).
  void close();
  /// Index bytes written and not yet read by the replay (live recordings; 0 otherwise).
  std::size_t unread_index_bytes() const noexcept;
  const std::string& directory() const noexcept { return dir_; }

 private:
  void write_file(const std::string& name, const std::string& header, const void* data,
                  std::size_t bytes);
  struct Live {};
  FakenectRecorder(std::string directory, Live, int keep_frames);
  std::string dir_;
  std::FILE* index_ = nullptr;
  bool live_ = false;
  int keep_frames_ = 0;
  std::deque<std::string> files_;  // the frame files on disk, oldest first (keep_frames_ > 0)
};

}  // namespace trackpick::drivers
