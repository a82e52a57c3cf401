// crvios-estimator-worker: the child process of estimator isolation
// (crvios/host/run/isolated_estimator.hpp). It loads one estimator plugin
// and serves the host's calls on descriptor 3, one at a time, reading the
// frames' images from the shared memory on descriptor 4; it ends when the
// host says so or closes the socket. Started only by the host.
//
// Tests only: CRVIOS_FAULT_INJECT (crvios/host/run/fault_injection.hpp) makes it crash
// or hang in the add_frame of given frame indices.
#include <malloc.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <exception>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "crvios/host/plugin_host/instances.hpp"
#include "crvios/host/plugin_host/plugin_library.hpp"
#include "crvios/host/run/fault_injection.hpp"
#include "run/worker_protocol.hpp"

namespace {

namespace w = crvios::run::worker;
using crvios::plugin_host::EstimatorInstance;
using crvios::plugin_host::PluginLibrary;

int64_t cpu_ns(clockid_t clock) {
  timespec ts{};
  clock_gettime(clock, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

class Server {
 public:
  explicit Server(std::vector<crvios::run::InjectedFault> faults) : channel_(w::kSocketFd), faults_(std::move(faults)) {}

  /// Serves until Quit or a closed socket; the exit status.
  int run() {
    std::vector<uint8_t> payload;
    for (;;) {
      w::RequestHeader request;
      if (channel_.receive(&request, sizeof request, -1) != w::Channel::Status::Ok) return 0;
      if (request.payload_size > w::kMaxPayload) return 3;
      payload.resize(request.payload_size);
      if (channel_.receive(payload.data(), payload.size(), -1) != w::Channel::Status::Ok) return 0;
      const auto op = static_cast<w::Op>(request.op);
      w::Reader in(payload.data(), payload.size());
      if (op == w::Op::AddImu) {
        imu(in);
        continue;
      }
      w::Writer out;
      const int64_t cpu0 = cpu_ns(CLOCK_THREAD_CPUTIME_ID);
      int32_t rc = serve(op, in, out);
      const int64_t cpu1 = cpu_ns(CLOCK_THREAD_CPUTIME_ID);
      if (!in.ok()) {
        rc = CRVIOS_ERR_INVALID_ARGUMENT;
        out = w::Writer();
        out.put_bytes("malformed request", 17);
      }
      if (op == w::Op::Quit) estimator_.reset();
      w::ReplyHeader reply;
      reply.rc = rc;
      reply.payload_size = static_cast<uint32_t>(out.bytes().size());
      reply.call_cpu_ns = cpu1 - cpu0;
      reply.process_cpu_ns = cpu_ns(CLOCK_PROCESS_CPUTIME_ID);
      reply.imu_refused = imu_refused_;
      reply.imu_rc = imu_rc_;
      reply.imu_t_ns = imu_t_ns_;
      std::memcpy(reply.imu_error, imu_error_, sizeof reply.imu_error);
      imu_refused_ = 0;
      if (channel_.send(&reply, sizeof reply, out.bytes()) != w::Channel::Status::Ok) return 0;
      if (op == w::Op::Quit) return 0;
    }
  }

 private:
  const crvios_estimator* raw() const { return estimator_.raw(); }

  /// An AddImu request: no reply of its own; a refusal is reported with the next reply.
  void imu(w::Reader& in) {
    const auto sample = in.get<crvios_imu_sample>();
    const int32_t rc = !in.ok() ? CRVIOS_ERR_INVALID_ARGUMENT
                       : estimator_ ? raw()->add_imu(raw(), &sample)
                                    : CRVIOS_ERR_BAD_STATE;
    if (rc >= 0) return;
    if (imu_refused_++ > 0) return;
    imu_rc_ = rc;
    imu_t_ns_ = sample.t_ns;
    std::memset(imu_error_, 0, sizeof imu_error_);
    if (estimator_) raw()->last_error(raw(), imu_error_, sizeof imu_error_);
  }

  int32_t serve(w::Op op, w::Reader& in, w::Writer& out) {
    if (op == w::Op::Create) return create(in, out);
    if (op == w::Op::Quit) return CRVIOS_OK;
    if (!estimator_) {
      out.put_bytes("no estimator created", 20);
      return CRVIOS_ERR_BAD_STATE;
    }
    const crvios_estimator* e = raw();
    switch (op) {
      case w::Op::ParamCount: return static_cast<int32_t>(e->param_count(e));
      case w::Op::ParamInfo: {
        const auto index = in.get<uint32_t>();
        crvios_param_info info{};
        info.struct_size = in.get<uint32_t>();
        const int32_t rc = e->param_info(e, index, &info);
        out.put(info);
        return rc;
      }
      case w::Op::ParamGet: {
        double value = 0;
        const int32_t rc = e->param_get(e, in.get_string().c_str(), &value);
        out.put(value);
        return rc;
      }
      case w::Op::ParamSet: {
        const std::string id = in.get_string();
        return e->param_set(e, id.c_str(), in.get<double>());
      }
      case w::Op::Start: return e->start(e);
      case w::Op::Sync: return CRVIOS_OK;
      case w::Op::AddFrame: return frame(in, out);
      case w::Op::GetState: {
        crvios_state state{};
        state.struct_size = in.get<uint32_t>();
        const int32_t rc = e->get_state(e, &state);
        out.put(state);
        return rc;
      }
      case w::Op::GetFrameStats: {
        crvios_frame_stats stats{};
        stats.struct_size = in.get<uint32_t>();
        const int32_t rc = e->get_frame_stats(e, &stats);
        out.put(stats);
        return rc;
      }
      case w::Op::LastError: {
        char text[CRVIOS_TEXT_SIZE * 4] = {0};
        e->last_error(e, text, sizeof text);
        out.put_bytes(text, strnlen(text, sizeof text));
        return CRVIOS_OK;
      }
      case w::Op::HasStageTimes: return stage_times() != nullptr ? 1 : 0;
      case w::Op::HasWarmStart: return warm_start() != nullptr ? 1 : 0;
      case w::Op::WarmStart: {
        crvios_warm_state state{};
        in.get_bytes(&state, sizeof state);
        if (warm_start() == nullptr) return CRVIOS_ERR_UNSUPPORTED;
        return warm_start()->warm_start(e, &state);
      }
      case w::Op::StageCount: return stage_times() != nullptr ? static_cast<int32_t>(stage_times()->stage_count(e)) : 0;
      case w::Op::StageInfo: {
        const auto index = in.get<uint32_t>();
        crvios_stage_info info{};
        info.struct_size = in.get<uint32_t>();
        if (stage_times() == nullptr) return CRVIOS_ERR_UNSUPPORTED;
        const int32_t rc = stage_times()->stage_info(e, index, &info);
        out.put(info);
        return rc;
      }
      case w::Op::StageLastFrame: {
        const auto capacity = std::min<uint32_t>(in.get<uint32_t>(), CRVIOS_MAX_STAGES);
        if (stage_times() == nullptr) return CRVIOS_ERR_UNSUPPORTED;
        int64_t t_ns = 0;
        std::vector<int64_t> ns(capacity, 0);
        const int32_t rc = stage_times()->last_frame(e, &t_ns, capacity > 0 ? ns.data() : nullptr, capacity);
        out.put(t_ns);
        for (int64_t v : ns) out.put(v);
        return rc;
      }
      default: out.put_bytes("unknown request", 15); return CRVIOS_ERR_UNSUPPORTED;
    }
  }

  int32_t create(w::Reader& in, w::Writer& out) {
    const std::string library_path = in.get_string();
    const std::string plugin_id = in.get_string();
    const std::string config_json = in.get_string();
    const auto calibration = in.get<crvios_calibration>();
    if (!in.ok()) return CRVIOS_ERR_INVALID_ARGUMENT;
    try {
      library_ = PluginLibrary::open(library_path);
      estimator_ = library_->create_estimator(plugin_id, config_json, calibration);
      return CRVIOS_OK;
    } catch (const std::exception& e) {
      const std::string text = e.what();
      out.put_bytes(text.data(), text.size());
      return CRVIOS_ERR_BAD_CONFIG;
    }
  }

  const crvios_stage_times_ext* stage_times() const {
    const void* ext = estimator_.get_extension(CRVIOS_EXT_STAGE_TIMES);
    return static_cast<const crvios_stage_times_ext*>(ext);
  }

  const crvios_warm_start_ext* warm_start() const {
    return static_cast<const crvios_warm_start_ext*>(estimator_.get_extension(CRVIOS_EXT_WARM_START));
  }

  /// The injected fault of this frame, if any: the crash is a real one (the
  /// default SIGSEGV action, no core file), the hang a sleep the host's call
  /// timeout ends.
  void inject_fault(uint64_t frame_index) const {
    for (const crvios::run::InjectedFault& f : faults_) {
      if (f.frame_index != frame_index) continue;
      if (f.kind == crvios::run::InjectedFault::Kind::Crash) {
        const rlimit no_core{0, 0};
        setrlimit(RLIMIT_CORE, &no_core);
        signal(SIGSEGV, SIG_DFL);
        raise(SIGSEGV);
      }
      for (;;) pause();
    }
  }

  bool map_shared(uint64_t bytes) {
    if (bytes <= mapped_size_) return true;
    void* p = mmap(nullptr, bytes, PROT_READ, MAP_SHARED, w::kSharedMemoryFd, 0);
    if (p == MAP_FAILED) return false;
    if (mapped_ != nullptr) munmap(mapped_, mapped_size_);
    mapped_ = p;
    mapped_size_ = bytes;
    return true;
  }

  int32_t frame(w::Reader& in, w::Writer& out) {
    const auto header = in.get<w::FrameHeader>();
    if (!in.ok() || header.image_count > CRVIOS_MAX_CAMERAS * 4) return CRVIOS_ERR_INVALID_ARGUMENT;
    if (!map_shared(header.shared_bytes)) {
      const std::string text = std::string("worker: cannot map the frame memory (") + std::strerror(errno) + ")";
      out.put_bytes(text.data(), text.size());
      return CRVIOS_ERR_INTERNAL;
    }
    std::vector<crvios_image> images(header.image_count);
    for (auto& image : images) {
      const auto wire = in.get<w::FrameImage>();
      image.struct_size = sizeof image;
      image.width = wire.width;
      image.height = wire.height;
      image.stride_bytes = wire.stride_bytes;
      image.pixel_format = wire.pixel_format;
      image.camera_index = wire.camera_index;
      image.data = wire.has_data != 0 && wire.offset < mapped_size_ ? static_cast<const uint8_t*>(mapped_) + wire.offset
                                                                    : nullptr;
    }
    if (!in.ok()) return CRVIOS_ERR_INVALID_ARGUMENT;
    inject_fault(header.frame_index);
    crvios_frame f{};
    f.struct_size = sizeof f;
    f.image_count = header.image_count;
    f.t_ns = header.t_ns;
    f.images = images.data();
    const int32_t rc = raw()->add_frame(raw(), &f);
    if (rc >= 0) after_frame(out);
    return rc;
  }

  /// What the player asks after an accepted frame, asked now (getters: the
  /// estimator's state is the same whether they run here or a call later).
  void after_frame(w::Writer& out) {
    const crvios_estimator* e = raw();
    w::FrameAfter after;
    after.stats.struct_size = sizeof after.stats;
    after.stats_rc = e->get_frame_stats(e, &after.stats);
    after.state.struct_size = sizeof after.state;
    after.state_rc = e->get_state(e, &after.state);
    if (const crvios_stage_times_ext* ext = stage_times()) {
      after.stage_count = std::min<uint32_t>(ext->stage_count(e), CRVIOS_MAX_STAGES);
      after.stages_rc = ext->last_frame(e, &after.stage_t_ns, after.stage_ns, after.stage_count);
    }
    out.put(after);
  }

  w::Channel channel_;
  std::vector<crvios::run::InjectedFault> faults_;
  std::shared_ptr<PluginLibrary> library_;
  EstimatorInstance estimator_;  // after library_: destroyed first
  void* mapped_ = nullptr;
  uint64_t mapped_size_ = 0;
  uint32_t imu_refused_ = 0;  ///< since the last reply
  int32_t imu_rc_ = 0;
  int64_t imu_t_ns_ = 0;
  char imu_error_[sizeof(w::ReplyHeader::imu_error)] = {0};
};

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2 || std::strcmp(argv[1], w::kServeArgument) != 0) {
    std::fprintf(stderr,
                 "crvios-estimator-worker runs an estimator plugin for the crvios host (profile option "
                 "estimator.isolation \"process\"); the host starts it, it is not meant to be run by hand\n");
    return 2;
  }
  // The plugin runs on this process's main thread, whose malloc arena
  // gives freed memory back at once (brk trimming, and buffers above the
  // mmap threshold unmapped): a frame's image pyramids then fault their
  // pages in again on every frame, measurably (page faults +40 % over a run,
  // each one a trap on a virtual machine). Keep freed memory for the next
  // frame, as the host's estimator thread's arena does in-process.
  mallopt(M_MMAP_THRESHOLD, 64 << 20);
  mallopt(M_TRIM_THRESHOLD, 512 << 20);
  std::vector<crvios::run::InjectedFault> faults;
  try {
    faults = crvios::run::faults_from_environment();
  } catch (const std::exception& e) {
    // The host checked it before starting this process; say so all the same.
    std::fprintf(stderr, "crvios-estimator-worker: %s\n", e.what());
    return 2;
  }
  Server server(std::move(faults));
  return server.run();
}
