#include "crvios/host/run/isolated_estimator.hpp"

#include <fcntl.h>
#include <sched.h>
#include <signal.h>
#include <spawn.h>
#include <sys/mman.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <boost/dll/runtime_symbol_info.hpp>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <thread>
#include <utility>

#include "crvios/host/error.hpp"
#include "crvios/host/run/fault_injection.hpp"
#include "run/worker_protocol.hpp"

extern char** environ;

namespace crvios::run {

namespace {

using worker::Channel;
using worker::monotonic_ns;
using worker::Op;
using worker::Reader;
using worker::ReplyHeader;
using worker::RequestHeader;
using worker::Writer;

const char* op_name(Op op) {
  switch (op) {
    case Op::Create: return "create";
    case Op::ParamCount: return "param_count";
    case Op::ParamInfo: return "param_info";
    case Op::ParamGet: return "param_get";
    case Op::ParamSet: return "param_set";
    case Op::Start: return "start";
    case Op::AddImu: return "add_imu";
    case Op::AddFrame: return "add_frame";
    case Op::GetState: return "get_state";
    case Op::GetFrameStats: return "get_frame_stats";
    case Op::LastError: return "last_error";
    case Op::HasStageTimes: return "get_extension";
    case Op::StageCount: return "stage_count";
    case Op::StageInfo: return "stage_info";
    case Op::StageLastFrame: return "last_frame";
    case Op::Quit: return "destroy";
    case Op::Sync: return "add_imu";
    case Op::HasWarmStart: return "get_extension";
    case Op::WarmStart: return "warm_start";
  }
  return "?";
}

std::string number_text(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", v);
  return text;
}

/// Bytes of one image as the ABI lays it out: rows stride_bytes apart, the
/// last one as long as a row of pixels (the stride for a format unknown here).
size_t image_bytes(const crvios_image& image) {
  if (image.height == 0 || image.data == nullptr) return 0;
  const size_t row = image.pixel_format == CRVIOS_PIXEL_GRAY8 ? image.width : image.stride_bytes;
  return static_cast<size_t>(image.stride_bytes) * (image.height - 1) + row;
}

class WorkerProxy final : public WorkerLink {
 public:
  explicit WorkerProxy(const IsolationSpec& spec) : spec_(spec) {
    vtable_.struct_size = sizeof vtable_;
    vtable_.plugin_data = this;
    vtable_.destroy = &destroy;
    vtable_.param_count = &param_count;
    vtable_.param_info = &param_info;
    vtable_.param_get = &param_get;
    vtable_.param_set = &param_set;
    vtable_.start = &start;
    vtable_.add_imu = &add_imu;
    vtable_.add_frame = &add_frame;
    vtable_.get_state = &get_state;
    vtable_.get_frame_stats = &get_frame_stats;
    vtable_.last_error = &last_error;
    vtable_.get_extension = &get_extension;
    stage_ext_.struct_size = sizeof stage_ext_;
    stage_ext_.stage_count = &stage_count;
    stage_ext_.stage_info = &stage_info;
    stage_ext_.last_frame = &stage_last_frame;
    warm_ext_.struct_size = sizeof warm_ext_;
    warm_ext_.warm_start = &warm_start;
    // A bad fault spec is the user's error, said before any worker starts.
    (void)faults_from_environment();
    spawn();
  }
  ~WorkerProxy() override { end_worker(); }
  WorkerProxy(const WorkerProxy&) = delete;
  WorkerProxy& operator=(const WorkerProxy&) = delete;

  const crvios_estimator* vtable() const { return &vtable_; }
  static bool owns(const crvios_estimator* raw) { return raw != nullptr && raw->destroy == &destroy; }
  static const WorkerProxy* of(const crvios_estimator* raw) { return static_cast<const WorkerProxy*>(raw->plugin_data); }

  const std::optional<WorkerFailure>& failure() const override { return failure_; }
  int64_t last_frame_cpu_ns() const override { return last_frame_cpu_ns_; }
  int64_t worker_cpu_ns() const override { return worker_cpu_ns_; }
  int pid() const override { return static_cast<int>(pid_); }
  void next_frame_index(uint64_t frame_index) const override { next_frame_index_ = frame_index; }
  std::vector<ImuRefusal> take_imu_refusals() const override { return std::exchange(imu_refusals_, {}); }
  void adopt_affinity() const override {
    cpu_set_t set;
    CPU_ZERO(&set);
    if (pid_ > 0 && sched_getaffinity(0, sizeof set, &set) == 0) (void)sched_setaffinity(pid_, sizeof set, &set);
  }

 private:
  void spawn() {
    const std::string path = spec_.worker_path.empty() ? worker_executable() : spec_.worker_path;
    int sv[2];
    if (socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, sv) != 0)
      throw PluginError(std::string("estimator worker: socketpair failed (") + std::strerror(errno) + ")");
    channel_ = Channel(sv[0]);
    shm_fd_ = memfd_create("crvios-frames", MFD_CLOEXEC);
    if (shm_fd_ < 0) {
      close(sv[1]);
      throw PluginError(std::string("estimator worker: memfd_create failed (") + std::strerror(errno) + ")");
    }
    // Copies above the worker's fixed descriptors, so that neither dup2 of
    // the spawn overwrites the other's source.
    const int child_socket = fcntl(sv[1], F_DUPFD_CLOEXEC, 10);
    const int child_shm = fcntl(shm_fd_, F_DUPFD_CLOEXEC, 10);
    close(sv[1]);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, child_socket, worker::kSocketFd);
    posix_spawn_file_actions_adddup2(&actions, child_shm, worker::kSharedMemoryFd);
    std::string arg0 = path, arg1 = worker::kServeArgument;
    char* argv[] = {arg0.data(), arg1.data(), nullptr};
    const int rc = posix_spawn(&pid_, path.c_str(), &actions, nullptr, argv, environ);
    posix_spawn_file_actions_destroy(&actions);
    close(child_socket);
    close(child_shm);
    if (rc != 0) {
      pid_ = -1;
      throw PluginError(path + ": cannot start the estimator worker (" + std::strerror(rc) +
                        "); it is needed for estimator isolation \"process\" (set CRVIOS_ESTIMATOR_WORKER to its path)");
    }
    Writer w;
    w.put_string(spec_.library_path).put_string(spec_.plugin_id).put_string(spec_.config_json).put(spec_.calibration);
    std::vector<uint8_t> reply;
    const int32_t status = call(Op::Create, w, setup_timeout(), &reply);
    if (failure_) throw PluginError("plugin '" + spec_.plugin_id + "': " + failure_->detail);
    if (status < 0)
      throw PluginError("plugin '" + spec_.plugin_id + "' (in its worker process): " +
                        std::string(reply.begin(), reply.end()));
  }

  double setup_timeout() const { return std::max(spec_.timeout_s, kMinSetupTimeout_s); }

  /// Waits up to `wait_ns` for the worker to end; true once reaped.
  bool reap(int64_t wait_ns, int& status) {
    const int64_t until = monotonic_ns() + wait_ns;
    for (;;) {
      const pid_t r = waitpid(pid_, &status, WNOHANG);
      if (r == pid_ || (r < 0 && errno != EINTR)) {
        pid_ = -1;
        return r >= 0;
      }
      if (monotonic_ns() >= until) return false;
      std::this_thread::sleep_for(std::chrono::microseconds(500));
    }
  }

  void kill_and_reap(int& status) {
    if (pid_ <= 0) return;
    kill(pid_, SIGKILL);
    while (waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
    }
    pid_ = -1;
  }

  static std::string during(Op op, bool with_imu) {
    return std::string(op_name(op)) + (with_imu ? " (or the IMU samples sent before it)" : "");
  }

  /// The worker stopped answering `op` (the socket closed or broke): what it died of.
  void died(Op op, bool with_imu = false) {
    int status = 0;
    std::string reason = "closed";
    if (reap(1'000'000'000, status)) {
      if (WIFSIGNALED(status)) {
        const char* abbrev = sigabbrev_np(WTERMSIG(status));
        reason = abbrev != nullptr ? std::string("SIG") + abbrev : "signal " + std::to_string(WTERMSIG(status));
      } else if (WIFEXITED(status)) {
        reason = "exit " + std::to_string(WEXITSTATUS(status));
      }
    } else {
      kill_and_reap(status);
    }
    fail(reason, "estimator worker (" + spec_.plugin_id + ") ended during " + during(op, with_imu) +
                     (reason == "closed" ? ": it closed the connection (killed)" : ": " + reason));
  }

  void timed_out(Op op, bool with_imu, double timeout_s) {
    int status = 0;
    kill_and_reap(status);
    fail("timeout", "estimator worker (" + spec_.plugin_id + ") did not answer " + during(op, with_imu) + " within " +
                        number_text(timeout_s) + " s (estimator.isolation_timeout_s); killed");
  }

  void fail(const std::string& reason, const std::string& detail) {
    failure_ = WorkerFailure{reason, detail, monotonic_ns()};
  }

  /// One call: the IMU samples waiting (add_imu), the request, then its
  /// reply within `timeout_s`. The status the worker's plugin returned, or
  /// CRVIOS_ERR_INTERNAL once the worker is gone (failure() says why).
  int32_t call(Op op, const Writer& payload, double timeout_s, std::vector<uint8_t>* reply = nullptr) {
    after_valid_ = false;
    if (failure_) return CRVIOS_ERR_INTERNAL;
    RequestHeader request;
    request.op = static_cast<uint32_t>(op);
    request.payload_size = static_cast<uint32_t>(payload.bytes().size());
    const bool with_imu = !pending_imu_.empty();
    const Channel::Status sent = channel_.send(&request, sizeof request, payload.bytes(), pending_imu_);
    pending_imu_.clear();
    pending_imu_count_ = 0;
    if (sent != Channel::Status::Ok) {
      died(op, with_imu);
      return CRVIOS_ERR_INTERNAL;
    }
    const auto timeout_ns = static_cast<int64_t>(timeout_s * 1e9);
    ReplyHeader header;
    Channel::Status got = channel_.receive(&header, sizeof header, timeout_ns);
    std::vector<uint8_t> body;
    if (got == Channel::Status::Ok) {
      if (header.payload_size > worker::kMaxPayload) {
        int status = 0;
        kill_and_reap(status);
        fail("closed", "estimator worker (" + spec_.plugin_id + ") sent a garbled answer to " + op_name(op) + "; killed");
        return CRVIOS_ERR_INTERNAL;
      }
      body.resize(header.payload_size);
      got = channel_.receive(body.data(), body.size(), timeout_ns);
    }
    if (got == Channel::Status::Timeout) {
      timed_out(op, with_imu, timeout_s);
      return CRVIOS_ERR_INTERNAL;
    }
    if (got == Channel::Status::Closed) {
      died(op, with_imu);
      return CRVIOS_ERR_INTERNAL;
    }
    worker_cpu_ns_ = header.process_cpu_ns;
    if (header.imu_refused > 0) {
      header.imu_error[sizeof header.imu_error - 1] = '\0';
      imu_refusals_.push_back(ImuRefusal{header.imu_t_ns, header.imu_rc, header.imu_error, header.imu_refused});
    }
    if (op == Op::AddFrame) {
      last_frame_cpu_ns_ = header.call_cpu_ns;
      if (header.rc >= 0 && body.size() == sizeof after_) {
        std::memcpy(&after_, body.data(), sizeof after_);
        after_valid_ = true;
      }
    }
    if (reply != nullptr) *reply = std::move(body);
    return header.rc;
  }

  int32_t call(Op op, const Writer& payload, std::vector<uint8_t>* reply = nullptr) {
    return call(op, payload, spec_.timeout_s, reply);
  }

  /// A call that fills a struct of the caller's struct_size.
  template <class Struct>
  int32_t fill(Op op, Writer& w, Struct* out) {
    if (out == nullptr) return CRVIOS_ERR_INVALID_ARGUMENT;
    const uint32_t size = std::min<uint32_t>(out->struct_size, sizeof(Struct));
    w.put(size);
    std::vector<uint8_t> reply;
    const int32_t rc = call(op, w, &reply);
    if (!failure_) std::memcpy(static_cast<void*>(out), reply.data(), std::min<size_t>(size, reply.size()));
    return rc;
  }

  void end_worker() {
    if (pid_ > 0 && !failure_) {
      RequestHeader quit;
      quit.op = static_cast<uint32_t>(Op::Quit);
      ReplyHeader header;
      if (channel_.send(&quit, sizeof quit, {}) == Channel::Status::Ok)
        (void)channel_.receive(&header, sizeof header, 2'000'000'000);
    }
    int status = 0;
    if (pid_ > 0 && !reap(1'000'000'000, status)) kill_and_reap(status);
    if (channel_.fd() >= 0) close(channel_.fd());
    if (shm_ != nullptr) munmap(shm_, shm_size_);
    if (shm_fd_ >= 0) close(shm_fd_);
  }

  bool ensure_shared(size_t bytes) {
    if (bytes <= shm_size_) return true;
    const size_t size = std::max(bytes, shm_size_ * 2);
    if (ftruncate(shm_fd_, static_cast<off_t>(size)) != 0) return false;
    void* p = mmap(nullptr, size, PROT_READ | PROT_WRITE, MAP_SHARED, shm_fd_, 0);
    if (p == MAP_FAILED) return false;
    if (shm_ != nullptr) munmap(shm_, shm_size_);
    shm_ = p;
    shm_size_ = size;
    return true;
  }

  int32_t frame(const crvios_frame* f) {
    last_frame_cpu_ns_ = 0;
    if (f == nullptr || (f->image_count > 0 && f->images == nullptr)) return CRVIOS_ERR_INVALID_ARGUMENT;
    std::vector<worker::FrameImage> images(f->image_count);
    size_t total = 0;
    for (uint32_t i = 0; i < f->image_count; ++i) {
      images[i].offset = total;
      total += (image_bytes(f->images[i]) + 63) / 64 * 64;
    }
    if (!ensure_shared(total)) {
      error_ = std::string("estimator worker: cannot grow the shared frame memory (") + std::strerror(errno) + ")";
      return CRVIOS_ERR_INTERNAL;
    }
    for (uint32_t i = 0; i < f->image_count; ++i) {
      const crvios_image& image = f->images[i];
      worker::FrameImage& out = images[i];
      out.width = image.width;
      out.height = image.height;
      out.stride_bytes = image.stride_bytes;
      out.pixel_format = image.pixel_format;
      out.camera_index = image.camera_index;
      out.has_data = image.data != nullptr;
      const size_t n = image_bytes(image);
      if (n > 0) std::memcpy(static_cast<uint8_t*>(shm_) + out.offset, image.data, n);
    }
    worker::FrameHeader header;
    header.t_ns = f->t_ns;
    header.image_count = f->image_count;
    header.shared_bytes = shm_size_;
    header.frame_index = next_frame_index_;
    Writer w;
    w.put(header);
    for (const auto& image : images) w.put(image);
    return call(Op::AddFrame, w);
  }

  // ------------------------------------------------------------ the vtable
  static WorkerProxy* self(const crvios_estimator* e) { return static_cast<WorkerProxy*>(e->plugin_data); }

  /// param_count, stage_count: the count is the status; 0 on an error.
  uint32_t count(Op op) {
    const int32_t rc = call(op, Writer());
    return rc < 0 ? 0u : static_cast<uint32_t>(rc);
  }
  /// param_info, stage_info: the descriptor at `index`.
  template <class Info>
  int32_t info(Op op, uint32_t index, Info* out) {
    Writer w;
    w.put(index);
    return fill(op, w, out);
  }

  static void destroy(const crvios_estimator* e) { delete self(e); }
  static uint32_t param_count(const crvios_estimator* e) { return self(e)->count(Op::ParamCount); }
  static int32_t param_info(const crvios_estimator* e, uint32_t index, crvios_param_info* out) {
    return self(e)->info(Op::ParamInfo, index, out);
  }
  static int32_t param_get(const crvios_estimator* e, const char* id, double* value) {
    if (id == nullptr || value == nullptr) return CRVIOS_ERR_INVALID_ARGUMENT;
    Writer w;
    w.put_string(id);
    std::vector<uint8_t> reply;
    const int32_t rc = self(e)->call(Op::ParamGet, w, &reply);
    if (rc == CRVIOS_OK && reply.size() == sizeof(double)) std::memcpy(value, reply.data(), sizeof(double));
    return rc;
  }
  static int32_t param_set(const crvios_estimator* e, const char* id, double value) {
    if (id == nullptr) return CRVIOS_ERR_INVALID_ARGUMENT;
    Writer w;
    w.put_string(id).put(value);
    return self(e)->call(Op::ParamSet, w);
  }
  static int32_t start(const crvios_estimator* e) {
    WorkerProxy* p = self(e);
    return p->call(Op::Start, Writer(), p->setup_timeout());
  }
  /// Answers at once: the sample goes with the next request, whose reply
  /// says whether it was refused (take_imu_refusals). A long run of samples
  /// without a frame is flushed every kImuBatch.
  static int32_t add_imu(const crvios_estimator* e, const crvios_imu_sample* sample) {
    if (sample == nullptr) return CRVIOS_ERR_INVALID_ARGUMENT;
    WorkerProxy* p = self(e);
    if (p->failure_) return CRVIOS_ERR_INTERNAL;
    p->after_valid_ = false;
    RequestHeader request;
    request.op = static_cast<uint32_t>(Op::AddImu);
    request.payload_size = sizeof *sample;
    const auto* h = reinterpret_cast<const uint8_t*>(&request);
    const auto* b = reinterpret_cast<const uint8_t*>(sample);
    p->pending_imu_.insert(p->pending_imu_.end(), h, h + sizeof request);
    p->pending_imu_.insert(p->pending_imu_.end(), b, b + sizeof *sample);
    if (++p->pending_imu_count_ >= kImuBatch) p->call(Op::Sync, Writer());
    return p->failure_ ? CRVIOS_ERR_INTERNAL : CRVIOS_OK;
  }
  static int32_t add_frame(const crvios_estimator* e, const crvios_frame* frame) { return self(e)->frame(frame); }
  /// get_state, get_frame_stats: from the last add_frame's reply when no
  /// call came since, else asked.
  template <class Struct>
  int32_t after_or_ask(Op op, Struct* out, const Struct& after, int32_t after_rc) {
    if (after_valid_ && out != nullptr && out->struct_size == sizeof *out) {
      *out = after;
      return after_rc;
    }
    Writer w;
    return fill(op, w, out);
  }
  static int32_t get_state(const crvios_estimator* e, crvios_state* out) {
    WorkerProxy* p = self(e);
    return p->after_or_ask(Op::GetState, out, p->after_.state, p->after_.state_rc);
  }
  static int32_t get_frame_stats(const crvios_estimator* e, crvios_frame_stats* out) {
    WorkerProxy* p = self(e);
    return p->after_or_ask(Op::GetFrameStats, out, p->after_.stats, p->after_.stats_rc);
  }
  static uint32_t last_error(const crvios_estimator* e, char* buffer, uint32_t size) {
    WorkerProxy* p = self(e);
    std::string text;
    if (!p->error_.empty()) {
      text = p->error_;
      p->error_.clear();
    } else {
      std::vector<uint8_t> reply;
      p->call(Op::LastError, Writer(), &reply);
      text = p->failure_ ? p->failure_->detail : std::string(reply.begin(), reply.end());
    }
    if (buffer != nullptr && size > 0) {
      const size_t n = std::min<size_t>(text.size(), size - 1);
      std::memcpy(buffer, text.data(), n);
      buffer[n] = '\0';
    }
    return static_cast<uint32_t>(text.size());
  }
  static const void* get_extension(const crvios_estimator* e, const char* id) {
    WorkerProxy* p = self(e);
    // Only crvios.stage_times/1 and crvios.warm_start/1 cross the process
    // boundary; an extension made of other calls would need forwarding of its own.
    if (id != nullptr && std::strcmp(id, CRVIOS_EXT_WARM_START) == 0) {
      if (p->has_warm_start_ < 0) p->has_warm_start_ = p->call(Op::HasWarmStart, Writer()) == 1 ? 1 : 0;
      return p->has_warm_start_ == 1 ? &p->warm_ext_ : nullptr;
    }
    if (id == nullptr || std::strcmp(id, CRVIOS_EXT_STAGE_TIMES) != 0) return nullptr;
    if (p->has_stage_times_ < 0) p->has_stage_times_ = p->call(Op::HasStageTimes, Writer()) == 1 ? 1 : 0;
    return p->has_stage_times_ == 1 ? &p->stage_ext_ : nullptr;
  }
  static int32_t warm_start(const crvios_estimator* e, const crvios_warm_state* state) {
    if (state == nullptr || state->struct_size == 0) return CRVIOS_ERR_INVALID_ARGUMENT;
    // As the caller filled it: a short struct reaches the plugin short.
    crvios_warm_state full{};
    std::memcpy(static_cast<void*>(&full), state, std::min<size_t>(state->struct_size, sizeof full));
    Writer w;
    w.put(full);
    return self(e)->call(Op::WarmStart, w);
  }
  static uint32_t stage_count(const crvios_estimator* e) { return self(e)->count(Op::StageCount); }
  static int32_t stage_info(const crvios_estimator* e, uint32_t index, crvios_stage_info* out) {
    return self(e)->info(Op::StageInfo, index, out);
  }
  static int32_t stage_last_frame(const crvios_estimator* e, int64_t* t_ns, int64_t* stage_ns, uint32_t capacity) {
    if (t_ns == nullptr || (stage_ns == nullptr && capacity > 0)) return CRVIOS_ERR_INVALID_ARGUMENT;
    WorkerProxy* p = self(e);
    if (p->after_valid_ && p->after_.stages_rc != CRVIOS_ERR_UNSUPPORTED && capacity >= p->after_.stage_count) {
      if (p->after_.stages_rc == CRVIOS_OK) {
        *t_ns = p->after_.stage_t_ns;
        std::copy(p->after_.stage_ns, p->after_.stage_ns + p->after_.stage_count, stage_ns);
      }
      return p->after_.stages_rc;
    }
    Writer w;
    w.put(capacity);
    std::vector<uint8_t> reply;
    const int32_t rc = self(e)->call(Op::StageLastFrame, w, &reply);
    if (rc == CRVIOS_OK || rc == CRVIOS_ERR_BUFFER_TOO_SMALL) {
      Reader r(reply.data(), reply.size());
      *t_ns = r.get<int64_t>();
      for (uint32_t k = 0; k < capacity && r.ok(); ++k) stage_ns[k] = r.get<int64_t>();
    }
    return rc;
  }

  IsolationSpec spec_;
  crvios_estimator vtable_{};
  crvios_stage_times_ext stage_ext_{};
  int has_stage_times_ = -1;  ///< not asked yet
  crvios_warm_start_ext warm_ext_{};
  int has_warm_start_ = -1;  ///< not asked yet
  mutable uint64_t next_frame_index_ = 0;  ///< sent with the next add_frame (fault injection)
  pid_t pid_ = -1;
  Channel channel_;
  int shm_fd_ = -1;
  void* shm_ = nullptr;
  size_t shm_size_ = 0;
  std::optional<WorkerFailure> failure_;
  std::string error_;  ///< a host-side error of the last call, for last_error
  int64_t last_frame_cpu_ns_ = 0;
  int64_t worker_cpu_ns_ = 0;
  static constexpr size_t kImuBatch = 64;
  std::vector<uint8_t> pending_imu_;  ///< AddImu requests not sent yet
  size_t pending_imu_count_ = 0;
  mutable std::vector<ImuRefusal> imu_refusals_;
  worker::FrameAfter after_{};  ///< what came with the last add_frame's reply
  bool after_valid_ = false;    ///< no call since that reply
};

}  // namespace

plugin_host::EstimatorInstance spawn_isolated_estimator(const IsolationSpec& spec) {
  auto proxy = std::make_unique<WorkerProxy>(spec);
  // The instance's destroy deletes the proxy, which ends the worker.
  return plugin_host::EstimatorInstance(nullptr, proxy.release()->vtable(), spec.plugin_id);
}

const WorkerLink* worker_link_of(const plugin_host::EstimatorInstance& instance) {
  return WorkerProxy::owns(instance.raw()) ? WorkerProxy::of(instance.raw()) : nullptr;
}

std::string worker_executable() {
  namespace fs = std::filesystem;
  if (const char* env = std::getenv("CRVIOS_ESTIMATOR_WORKER"); env != nullptr && *env != '\0') return env;
  boost::dll::fs::error_code ec;
  const boost::dll::fs::path exe = boost::dll::program_location(ec);
  if (!ec) {
    const fs::path next_to = fs::path(exe.string()).parent_path() / "crvios-estimator-worker";
    std::error_code exists_ec;
    if (fs::exists(next_to, exists_ec)) return next_to.string();
  }
  return CRVIOS_WORKER_INSTALL_PATH;
}

}  // namespace crvios::run
