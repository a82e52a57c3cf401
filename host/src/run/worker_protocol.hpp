// The wire between the host and crvios-estimator-worker (profile option
// estimator.isolation "process"): one request, one reply, over a Unix
// stream socket; the images of a frame go through a shared memory file
// (memfd) both map. Each request is one call of the estimator ABI
// (estimator.h, stage_times.h) and carries what that call carries; the
// reply carries its status and what it fills in, plus the worker's CPU
// times (the host accounts them to the frame and to the run). Both ends
// are the same build, so structs travel as their bytes.
//
// Two exceptions keep the round trips (a context switch each way, costly
// on a virtual machine) to one per frame: add_imu has no reply of its own
// (the samples go with the next request; the reply of that one says which
// were refused), and add_frame's reply carries what the player asks next
// (frame stats, state, stage times), taken by the worker right after it.
//
// Fault injection (tests only): the worker reads CRVIOS_FAULT_INJECT
// (crvios/host/run/fault_injection.hpp) and crashes or hangs in the AddFrame of the frame
// indices it names; FrameHeader carries the player's frame index for that.
//
// The worker's descriptors: 3 is its end of the socket, 4 the shared
// memory file (posix_spawn's dup2 puts them there).
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include <crvios/crvios.h>

namespace crvios::run::worker {

inline constexpr int kSocketFd = 3;
inline constexpr int kSharedMemoryFd = 4;
/// The worker refuses to serve without it as argv[1], so that starting it by
/// hand explains itself instead of waiting on a descriptor it does not have.
inline constexpr const char* kServeArgument = "--serve-crvios-host";

enum class Op : uint32_t {
  Create = 1,     ///< string library path, string plugin id, string config JSON, crvios_calibration bytes
  ParamCount,     ///< -> rc = count
  ParamInfo,      ///< u32 index, u32 struct_size -> crvios_param_info bytes
  ParamGet,       ///< string id -> double
  ParamSet,       ///< string id, double
  Start,
  AddImu,         ///< crvios_imu_sample bytes
  AddFrame,       ///< FrameHeader, then FrameImage per image
  GetState,       ///< u32 struct_size -> crvios_state bytes
  GetFrameStats,  ///< u32 struct_size -> crvios_frame_stats bytes
  LastError,      ///< -> the text
  HasStageTimes,  ///< -> rc 1 when the estimator has crvios.stage_times/1
  StageCount,     ///< -> rc = count
  StageInfo,      ///< u32 index, u32 struct_size -> crvios_stage_info bytes
  StageLastFrame, ///< u32 capacity -> int64 t_ns, capacity x int64
  Quit,           ///< the worker destroys the instance and exits 0
  Sync,           ///< nothing; its reply reports the IMU samples sent before it
  HasWarmStart,   ///< -> rc 1 when the estimator has crvios.warm_start/1
  WarmStart,      ///< crvios_warm_state bytes
};

struct RequestHeader {
  uint32_t op = 0;
  uint32_t payload_size = 0;
};

struct ReplyHeader {
  int32_t rc = 0;
  uint32_t payload_size = 0;
  int64_t call_cpu_ns = 0;     ///< the worker thread's CPU time in this call
  int64_t process_cpu_ns = 0;  ///< the worker process's CPU time so far
  /// The AddImu requests since the previous reply that the estimator refused,
  /// and the first of them: its status, time and error text.
  uint32_t imu_refused = 0;
  int32_t imu_rc = 0;
  int64_t imu_t_ns = 0;
  char imu_error[160] = {0};
};

/// What follows AddFrame's reply when the frame was accepted (rc >= 0).
struct FrameAfter {
  int32_t stats_rc = 0;
  int32_t state_rc = 0;
  crvios_frame_stats stats{};
  crvios_state state{};
  int32_t stages_rc = CRVIOS_ERR_UNSUPPORTED;  ///< last_frame's, UNSUPPORTED without the extension
  uint32_t stage_count = 0;
  int64_t stage_t_ns = 0;
  int64_t stage_ns[CRVIOS_MAX_STAGES] = {0};
};

struct FrameHeader {
  int64_t t_ns = 0;
  uint32_t image_count = 0;
  uint32_t reserved = 0;
  uint64_t shared_bytes = 0;  ///< the shared memory file's size now (it only grows)
  uint64_t frame_index = 0;   ///< the player's index of the frame (fault injection)
};

struct FrameImage {
  uint32_t width = 0, height = 0, stride_bytes = 0, pixel_format = 0, camera_index = 0;
  uint32_t has_data = 0;
  uint64_t offset = 0;  ///< in the shared memory
};

/// Largest payload either side accepts: a garbled header must not make the
/// other allocate gigabytes.
inline constexpr uint32_t kMaxPayload = 1u << 24;

/// Payload building: values as their bytes, strings with a u32 length.
class Writer {
 public:
  template <class T>
  Writer& put(const T& value) {
    const auto* p = reinterpret_cast<const uint8_t*>(&value);
    bytes_.insert(bytes_.end(), p, p + sizeof value);
    return *this;
  }
  Writer& put_bytes(const void* data, size_t size) {
    const auto* p = static_cast<const uint8_t*>(data);
    bytes_.insert(bytes_.end(), p, p + size);
    return *this;
  }
  Writer& put_string(const std::string& text) {
    put(static_cast<uint32_t>(text.size()));
    return put_bytes(text.data(), text.size());
  }
  const std::vector<uint8_t>& bytes() const { return bytes_; }

 private:
  std::vector<uint8_t> bytes_;
};

/// Payload reading; ok() turns false, for good, at the first read past the end.
class Reader {
 public:
  Reader(const uint8_t* data, size_t size) : data_(data), size_(size) {}
  template <class T>
  T get() {
    T value{};
    get_bytes(&value, sizeof value);
    return value;
  }
  void get_bytes(void* out, size_t n) {
    if (!ok_ || size_ - pos_ < n) {
      ok_ = false;
      return;
    }
    std::memcpy(out, data_ + pos_, n);
    pos_ += n;
  }
  std::string get_string() {
    const uint32_t n = get<uint32_t>();
    if (!ok_ || size_ - pos_ < n) {
      ok_ = false;
      return {};
    }
    std::string out(reinterpret_cast<const char*>(data_ + pos_), n);
    pos_ += n;
    return out;
  }
  bool ok() const { return ok_; }

 private:
  const uint8_t* data_;
  size_t size_;
  size_t pos_ = 0;
  bool ok_ = true;
};

/// One end of the socket. Not thread-safe (one call at a time, as the ABI).
class Channel {
 public:
  enum class Status { Ok, Closed, Timeout };

  Channel() = default;
  explicit Channel(int fd) : fd_(fd) {}
  int fd() const { return fd_; }

  /// Writes `before`, `header` then `payload` in one go; Closed when the peer is gone.
  Status send(const void* header, size_t header_size, const std::vector<uint8_t>& payload,
              const std::vector<uint8_t>& before = {}) const;
  /// Reads exactly `size` bytes, waiting at most `timeout_ns` for each
  /// piece (< 0: no limit); what has arrived is taken first.
  Status receive(void* out, size_t size, int64_t timeout_ns);

 private:
  bool fill(int64_t timeout_ns);
  int fd_ = -1;
  int64_t socket_timeout_ns_ = -1;  ///< SO_RCVTIMEO as set (-1: none)
  std::vector<uint8_t> buffer_;     ///< received, not taken yet: [begin_, end_)
  size_t begin_ = 0, end_ = 0;
};

/// CLOCK_MONOTONIC now, ns.
int64_t monotonic_ns();

}  // namespace crvios::run::worker
