// crvios plugin SDK -- optional header-only C++17 helper for plugin authors.
//
// Lets a C++ author implement an estimator or a policy as a class and get the
// C glue (vtables, the exported entry point with version negotiation,
// parameter bookkeeping, argument and state checks, exception barriers) for
// free:
//
//   class MyEstimator : public crvios::sdk::Estimator {
//    public:
//     explicit MyEstimator(const crvios_estimator_config& config) {
//       declare_param({CRVIOS_PARAM_FRONTEND_MAX_FEATURES, "max features", "", 10, 500, 150, true, true});
//     }
//     int32_t on_imu(const crvios_imu_sample& s) override;
//     int32_t on_frame(const crvios_frame& f) override;
//     int32_t on_state(crvios_state& out) override;
//   };
//
// Per-stage times (extension crvios.stage_times/1, stage_times.h): declare
// the stages in the constructor with declare_stage({"frontend.pyramids",
// "image pyramids"}) and, inside on_frame, add each stage's thread CPU time
// with add_stage_ns(index, ns); the SDK publishes them when on_frame accepts
// the frame and answers the extension. An estimator that declares no stage
// does not have the extension.
//
// Warm start (extension crvios.warm_start/1, warm_start.h): override
// has_warm_start() to return true and on_warm_start(state); the SDK checks
// the lifecycle (once, after start, before any IMU sample or frame) and a
// NULL state, the class checks the values.
//   CRVIOS_LIBRARY(crvios::sdk::estimator_entry<MyEstimator>({"my_est", "My estimator", "1.0.0",
//                                                             "me", "what it is"}))
//
// Pose first (extension crvios.pose_first/1, pose_first.h): override
// has_pose_first() to return true, on_pending_frames() and
// on_solve_pending(); in on_frame, when split() is on, stop after the
// front-end and leave the back-end work for on_solve_pending. The SDK
// checks the lifecycle (set_split before start, solve after) and runs the
// waiting work before the next frame; stage times added in
// on_solve_pending join the frame's.
//
// Exceptions thrown by the class never cross the C boundary: they become
// CRVIOS_ERR_INTERNAL (or CRVIOS_ERR_BAD_CONFIG from a constructor) with the
// exception text in last_error.
#ifndef CRVIOS_SDK_PLUGIN_HPP
#define CRVIOS_SDK_PLUGIN_HPP

#include <crvios/crvios.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <exception>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace crvios::sdk {

/// Copies `full` into the caller's struct, writing at most out->struct_size
/// bytes, so that an older caller with a shorter struct is never overrun.
template <class T>
inline void copy_out(T full, T* out) {
  const uint32_t caller_size = out->struct_size;
  full.struct_size = static_cast<uint32_t>(std::min<size_t>(sizeof(T), caller_size));
  std::memcpy(static_cast<void*>(out), &full, full.struct_size);
}

/// Copies a string into a fixed C buffer, NUL-terminated, truncating.
inline void copy_string(const std::string& s, char* buffer, size_t size) {
  if (buffer == nullptr || size == 0) return;
  const size_t n = std::min(s.size(), size - 1);
  std::memcpy(buffer, s.data(), n);
  buffer[n] = '\0';
}

/// Thrown by a constructor for a configuration the plugin refuses.
struct ConfigError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// A parameter as a plugin declares it.
struct ParamSpec {
  std::string id;
  std::string name;
  std::string unit;
  double min_value;
  double max_value;
  double default_value;
  bool integer;
  bool online;  ///< false: may change only before start
};

/// The parameter table of one instance: descriptors, values, and the set
/// contract of params.h (refused sets leave the value unchanged).
class ParamTable {
 public:
  /// Declares a parameter. Throws std::logic_error on an inconsistent spec,
  /// since that is a bug of the plugin, not of its user.
  size_t declare(ParamSpec spec) {
    if (!(std::isfinite(spec.min_value) && std::isfinite(spec.max_value) && std::isfinite(spec.default_value)) ||
        spec.min_value > spec.default_value || spec.default_value > spec.max_value || spec.id.empty() ||
        spec.id.size() >= CRVIOS_ID_SIZE || find(spec.id.c_str()) >= 0)
      throw std::logic_error("inconsistent parameter spec: " + spec.id);
    values_.push_back(spec.default_value);
    specs_.push_back(std::move(spec));
    return specs_.size() - 1;
  }
  size_t size() const { return specs_.size(); }
  const ParamSpec& spec(size_t index) const { return specs_[index]; }
  double value(size_t index) const { return values_[index]; }
  /// Index of `id`, -1 when unknown.
  long find(const char* id) const {
    if (id == nullptr) return -1;
    for (size_t i = 0; i < specs_.size(); ++i)
      if (specs_[i].id == id) return static_cast<long>(i);
    return -1;
  }
  /// Value by id; throws std::out_of_range for an unknown id (plugin bug).
  double value(const char* id) const {
    const long i = find(id);
    if (i < 0) throw std::out_of_range(std::string("unknown parameter ") + id);
    return values_[static_cast<size_t>(i)];
  }
  int32_t info(uint32_t index, crvios_param_info* out) const {
    if (out == nullptr || out->struct_size == 0) return CRVIOS_ERR_INVALID_ARGUMENT;
    if (index >= specs_.size()) return CRVIOS_ERR_UNKNOWN_ID;
    const ParamSpec& s = specs_[index];
    crvios_param_info full{};
    full.type = s.integer ? CRVIOS_PARAM_INTEGER : CRVIOS_PARAM_REAL;
    full.mutability = s.online ? CRVIOS_PARAM_ONLINE : CRVIOS_PARAM_BEFORE_START;
    copy_string(s.id, full.id, sizeof full.id);
    copy_string(s.name, full.name, sizeof full.name);
    copy_string(s.unit, full.unit, sizeof full.unit);
    full.min_value = s.min_value;
    full.max_value = s.max_value;
    full.default_value = s.default_value;
    copy_out(full, out);
    return CRVIOS_OK;
  }
  int32_t get(const char* id, double* out) const {
    if (out == nullptr) return CRVIOS_ERR_INVALID_ARGUMENT;
    const long i = find(id);
    if (i < 0) return CRVIOS_ERR_UNKNOWN_ID;
    *out = values_[static_cast<size_t>(i)];
    return CRVIOS_OK;
  }
  /// Checks a set without applying it.
  int32_t check(const char* id, double value, bool started, long* index) const {
    const long i = find(id);
    if (i < 0) return CRVIOS_ERR_UNKNOWN_ID;
    const ParamSpec& s = specs_[static_cast<size_t>(i)];
    if (!std::isfinite(value) || value < s.min_value || value > s.max_value) return CRVIOS_ERR_OUT_OF_RANGE;
    if (s.integer && std::floor(value) != value) return CRVIOS_ERR_OUT_OF_RANGE;
    if (started && !s.online) return CRVIOS_ERR_BAD_STATE;
    *index = i;
    return CRVIOS_OK;
  }
  void assign(size_t index, double value) { values_[index] = value; }

 private:
  std::vector<ParamSpec> specs_;
  std::vector<double> values_;
};

/// A stage as an estimator declares it (see stage_times.h for the rules).
struct StageSpec {
  std::string name;         ///< "frontend.pyramids": dot-separated id
  std::string description;  ///< human readable
};

/// The stages of one estimator and their thread CPU times: those being
/// added up during the current on_frame, and those of the last frame
/// on_frame accepted (what crvios.stage_times/1 reports).
class StageTable {
 public:
  /// Declares a stage. Throws std::logic_error for an empty, too long or
  /// repeated name, or more than CRVIOS_MAX_STAGES stages (plugin bugs).
  size_t declare(StageSpec spec) {
    if (spec.name.empty() || spec.name.size() >= CRVIOS_ID_SIZE || specs_.size() >= CRVIOS_MAX_STAGES ||
        std::any_of(specs_.begin(), specs_.end(), [&](const StageSpec& s) { return s.name == spec.name; }))
      throw std::logic_error("inconsistent stage: " + spec.name);
    specs_.push_back(std::move(spec));
    current_.push_back(0);
    last_.push_back(0);
    return specs_.size() - 1;
  }
  size_t size() const { return specs_.size(); }
  const StageSpec& spec(size_t index) const { return specs_.at(index); }
  /// Adds to a stage's time in the frame being processed (several parts of
  /// one stage add up).
  void add(size_t index, int64_t ns) { current_.at(index) += ns; }

  // --- used by the glue ---
  void begin_frame() { std::fill(current_.begin(), current_.end(), 0); }
  void publish(int64_t t_ns) {
    last_ = current_;
    last_t_ns_ = t_ns;
    have_last_ = true;
  }
  int32_t info(uint32_t index, crvios_stage_info* out) const {
    if (out == nullptr || out->struct_size == 0) return CRVIOS_ERR_INVALID_ARGUMENT;
    if (index >= specs_.size()) return CRVIOS_ERR_UNKNOWN_ID;
    crvios_stage_info full{};
    copy_string(specs_[index].name, full.name, sizeof full.name);
    copy_string(specs_[index].description, full.description, sizeof full.description);
    copy_out(full, out);
    return CRVIOS_OK;
  }
  int32_t last_frame(int64_t* t_ns, int64_t* stage_ns, uint32_t capacity) const {
    if (t_ns == nullptr || (stage_ns == nullptr && capacity > 0)) return CRVIOS_ERR_INVALID_ARGUMENT;
    if (!have_last_) return CRVIOS_NOT_READY;
    *t_ns = last_t_ns_;
    const size_t n = std::min<size_t>(capacity, last_.size());
    std::copy(last_.begin(), last_.begin() + static_cast<std::ptrdiff_t>(n), stage_ns);
    return n < last_.size() ? CRVIOS_ERR_BUFFER_TOO_SMALL : CRVIOS_OK;
  }

 private:
  std::vector<StageSpec> specs_;
  std::vector<int64_t> current_, last_;
  int64_t last_t_ns_ = 0;
  bool have_last_ = false;
};

/// State and helpers common to both instance kinds.
class InstanceBase {
 public:
  virtual ~InstanceBase() = default;
  InstanceBase() = default;
  InstanceBase(const InstanceBase&) = delete;
  InstanceBase& operator=(const InstanceBase&) = delete;

  const ParamTable& params() const { return params_; }
  bool started() const { return started_; }

  /// Called after a parameter set was accepted and stored. Override to react
  /// (e.g. resize a buffer); the new value is already in params().
  virtual void on_param_changed(size_t /*index*/) {}
  virtual const void* on_extension(const char* /*extension_id*/) { return nullptr; }

  // --- used by the glue; plugin code rarely needs these directly ---
  int32_t set_param(const char* id, double value) {
    long index = -1;
    const int32_t status = params_.check(id, value, started_, &index);
    if (status != CRVIOS_OK) {
      fail(std::string("parameter set refused: ") + (id ? id : "(null)"));
      return status;
    }
    params_.assign(static_cast<size_t>(index), value);
    on_param_changed(static_cast<size_t>(index));
    return CRVIOS_OK;
  }
  uint32_t copy_error(char* buffer, uint32_t size) const {
    copy_string(error_, buffer, size);
    return static_cast<uint32_t>(error_.size());
  }
  /// Records an error text and returns `status` unchanged, for
  /// `return fail("why", CRVIOS_ERR_...)`.
  int32_t fail(std::string why, int32_t status = CRVIOS_ERR_INVALID_ARGUMENT) {
    error_ = std::move(why);
    return status;
  }
  void mark_started() { started_ = true; }

 protected:
  size_t declare_param(ParamSpec spec) { return params_.declare(std::move(spec)); }
  double param(size_t index) const { return params_.value(index); }

 private:
  ParamTable params_;
  std::string error_;
  bool started_ = false;
};

/// Base class of a C++ estimator. The glue checks the lifecycle (start once,
/// data only after start), NULL pointers, NaN IMU values, time order, pixel
/// format and image size against the calibration before calling on_*.
class Estimator : public InstanceBase {
 public:
  explicit Estimator(const crvios_estimator_config& config)
      : calibration_(config.calibration ? *config.calibration : crvios_calibration{}) {}
  const crvios_calibration& calibration() const { return calibration_; }

  virtual int32_t on_start() { return CRVIOS_OK; }
  virtual int32_t on_imu(const crvios_imu_sample& sample) = 0;
  virtual int32_t on_frame(const crvios_frame& frame) = 0;
  /// Fill `out` (already zeroed, struct_size set); return CRVIOS_NOT_READY
  /// when there is no estimate yet.
  virtual int32_t on_state(crvios_state& out) = 0;
  virtual int32_t on_frame_stats(crvios_frame_stats& /*out*/) { return CRVIOS_NOT_READY; }
  /// Minimum number of images a frame must carry (1 mono, 2 stereo).
  virtual uint32_t images_required() const { return 1; }

  /// The declared stages and their times (read by the glue).
  const StageTable& stage_table() const { return stages_; }

  /// True when the class implements on_warm_start (crvios.warm_start/1).
  virtual bool has_warm_start() const { return false; }
  /// The starting state; called at most once, after start, before data.
  virtual int32_t on_warm_start(const crvios_warm_state& /*state*/) { return CRVIOS_ERR_UNSUPPORTED; }

  int32_t checked_warm_start(const crvios_warm_state* s) {
    if (!started()) return fail("warm_start before start", CRVIOS_ERR_BAD_STATE);
    if (have_imu_ || have_frame_) return fail("warm_start after the first IMU sample or frame", CRVIOS_ERR_BAD_STATE);
    if (warm_started_) return fail("warm_start called twice", CRVIOS_ERR_BAD_STATE);
    if (s == nullptr) return fail("NULL warm-start state");
    const int32_t status = on_warm_start(*s);
    if (status >= 0) warm_started_ = true;
    return status;
  }

  /// True when the class implements the split (crvios.pose_first/1).
  virtual bool has_pose_first() const { return false; }
  /// Frames whose back-end work waits (0 or 1).
  virtual uint32_t on_pending_frames() const { return 0; }
  /// Does the waiting back-end work; called only when some waits.
  virtual int32_t on_solve_pending() { return CRVIOS_ERR_UNSUPPORTED; }
  /// The host asked add_frame to stop after the front-end.
  bool split() const { return split_; }

  int32_t checked_set_split(uint32_t on) {
    if (started()) return fail("set_split after start", CRVIOS_ERR_BAD_STATE);
    split_ = on != 0;
    return CRVIOS_OK;
  }
  int32_t checked_solve_pending() {
    if (!started()) return fail("solve_pending before start", CRVIOS_ERR_BAD_STATE);
    if (on_pending_frames() == 0) return CRVIOS_NOT_READY;
    const int32_t status = on_solve_pending();
    if (status >= 0) stages_.publish(last_frame_ns_);
    return status;
  }

  int32_t checked_imu(const crvios_imu_sample* s) {
    if (!started()) return fail("add_imu before start", CRVIOS_ERR_BAD_STATE);
    if (s == nullptr) return fail("NULL IMU sample");
    for (int k = 0; k < 3; ++k)
      if (!std::isfinite(s->gyro_i[k]) || !std::isfinite(s->accel_i[k])) return fail("non-finite IMU sample");
    if (have_imu_ && s->t_ns <= last_imu_ns_) return fail("IMU sample out of order", CRVIOS_ERR_OUT_OF_ORDER);
    have_imu_ = true;
    last_imu_ns_ = s->t_ns;
    return on_imu(*s);
  }
  int32_t checked_frame(const crvios_frame* f) {
    if (!started()) return fail("add_frame before start", CRVIOS_ERR_BAD_STATE);
    if (f == nullptr || (f->image_count > 0 && f->images == nullptr)) return fail("NULL frame");
    if (f->image_count < images_required())
      return fail("frame has too few images for this estimator", CRVIOS_ERR_UNSUPPORTED);
    for (uint32_t k = 0; k < f->image_count; ++k) {
      const crvios_image& im = f->images[k];
      if (im.pixel_format != CRVIOS_PIXEL_GRAY8) return fail("unsupported pixel format", CRVIOS_ERR_UNSUPPORTED);
      if (im.data == nullptr || im.stride_bytes < im.width) return fail("bad image buffer");
      if (im.camera_index >= calibration_.camera_count) return fail("image of an uncalibrated camera");
      const crvios_camera_calibration& cam = calibration_.cameras[im.camera_index];
      if (im.width != cam.width || im.height != cam.height)
        return fail("image size differs from the calibration");
    }
    if (have_frame_ && f->t_ns <= last_frame_ns_) return fail("frame out of order", CRVIOS_ERR_OUT_OF_ORDER);
    if (on_pending_frames() > 0) {
      // The host did not ask for the waiting work: it comes first.
      const int32_t solved = on_solve_pending();
      if (solved < 0) return solved;
      stages_.publish(last_frame_ns_);
    }
    have_frame_ = true;
    last_frame_ns_ = f->t_ns;
    stages_.begin_frame();
    const int32_t status = on_frame(*f);
    if (status >= 0) stages_.publish(f->t_ns);
    return status;
  }

 protected:
  /// Declares a stage of crvios.stage_times/1; call it in the constructor
  /// (the stage list is fixed once the instance exists). Returns its index.
  size_t declare_stage(StageSpec spec) { return stages_.declare(std::move(spec)); }
  /// Adds thread CPU time to a stage of the frame on_frame is processing.
  void add_stage_ns(size_t index, int64_t ns) { stages_.add(index, ns); }
  /// For helpers that declare or fill several stages at once.
  StageTable& stages() { return stages_; }

 private:
  StageTable stages_;
  crvios_calibration calibration_;
  bool have_imu_ = false, have_frame_ = false, warm_started_ = false, split_ = false;
  int64_t last_imu_ns_ = 0, last_frame_ns_ = 0;
};

/// Base class of a C++ policy.
class Policy : public InstanceBase {
 public:
  explicit Policy(const crvios_policy_config& /*config*/) {}
  virtual int32_t on_start(const crvios_policy_context& context, crvios_decision& initial) = 0;
  virtual int32_t on_imu(const crvios_imu_sample& /*sample*/) { return CRVIOS_OK; }
  virtual int32_t on_resource(const crvios_resource_sample& /*sample*/) { return CRVIOS_OK; }
  virtual int32_t on_decide(const crvios_frame_context& frame, crvios_decision& out) = 0;
  virtual int32_t on_frame_done(const crvios_frame_outcome& /*outcome*/) { return CRVIOS_OK; }
};

/// Helpers to fill a decision within the host's capacities.
inline int32_t add_change(crvios_decision& d, const std::string& id, double value) {
  if (d.changes == nullptr || d.change_count >= d.change_capacity) return CRVIOS_ERR_BUFFER_TOO_SMALL;
  crvios_param_change& c = d.changes[d.change_count++];
  copy_string(id, c.id, sizeof c.id);
  c.value = value;
  return CRVIOS_OK;
}
inline int32_t add_diagnostic(crvios_decision& d, const std::string& key, double value) {
  if (d.diagnostics == nullptr || d.diagnostic_count >= d.diagnostic_capacity) return CRVIOS_ERR_BUFFER_TOO_SMALL;
  crvios_diagnostic& g = d.diagnostics[d.diagnostic_count++];
  copy_string(key, g.key, sizeof g.key);
  g.value = value;
  return CRVIOS_OK;
}
inline void set_reason(crvios_decision& d, const std::string& why) { copy_string(why, d.reason, sizeof d.reason); }

namespace detail {

template <class F>
int32_t guard(InstanceBase* self, F&& f) {
  try {
    return f();
  } catch (const std::exception& e) {
    return self->fail(std::string("internal error: ") + e.what(), CRVIOS_ERR_INTERNAL);
  } catch (...) {
    return self->fail("internal error", CRVIOS_ERR_INTERNAL);
  }
}

/// The C vtable wrapper around one C++ instance; plugin_data points to it.
template <class Vtable, class Base>
struct Holder {
  Vtable vtable{};
  std::unique_ptr<Base> object;
  static Base* get(const Vtable* v) { return static_cast<Holder*>(v->plugin_data)->object.get(); }
};

using EstimatorHolder = Holder<crvios_estimator, Estimator>;

/// crvios.stage_times/1 over an instance's StageTable; one table serves
/// every instance of the library (it lives as long as the library).
inline const crvios_stage_times_ext* stage_times_extension() {
  using H = EstimatorHolder;
  static const crvios_stage_times_ext ext = [] {
    crvios_stage_times_ext x{};
    x.struct_size = sizeof x;
    x.stage_count = [](const crvios_estimator* s) { return static_cast<uint32_t>(H::get(s)->stage_table().size()); };
    x.stage_info = [](const crvios_estimator* s, uint32_t index, crvios_stage_info* out) {
      return H::get(s)->stage_table().info(index, out);
    };
    x.last_frame = [](const crvios_estimator* s, int64_t* t_ns, int64_t* stage_ns, uint32_t capacity) {
      Estimator* e = H::get(s);
      if (!e->started()) return e->fail("stage times before start", CRVIOS_ERR_BAD_STATE);
      return e->stage_table().last_frame(t_ns, stage_ns, capacity);
    };
    return x;
  }();
  return &ext;
}

/// crvios.warm_start/1 over Estimator::on_warm_start; one table per library.
inline const crvios_warm_start_ext* warm_start_extension() {
  using H = EstimatorHolder;
  static const crvios_warm_start_ext ext = [] {
    crvios_warm_start_ext x{};
    x.struct_size = sizeof x;
    x.warm_start = [](const crvios_estimator* s, const crvios_warm_state* state) {
      Estimator* e = H::get(s);
      return guard(e, [&] { return e->checked_warm_start(state); });
    };
    return x;
  }();
  return &ext;
}

/// crvios.pose_first/1 over the Estimator's split; one table per library.
inline const crvios_pose_first_ext* pose_first_extension() {
  using H = EstimatorHolder;
  static const crvios_pose_first_ext ext = [] {
    crvios_pose_first_ext x{};
    x.struct_size = sizeof x;
    x.set_split = [](const crvios_estimator* s, uint32_t on) {
      Estimator* e = H::get(s);
      return guard(e, [&] { return e->checked_set_split(on); });
    };
    x.pending_frames = [](const crvios_estimator* s) { return H::get(s)->on_pending_frames(); };
    x.solve_pending = [](const crvios_estimator* s) {
      Estimator* e = H::get(s);
      return guard(e, [&] { return e->checked_solve_pending(); });
    };
    return x;
  }();
  return &ext;
}

template <class T>
const crvios_estimator* make_estimator(const crvios_estimator_config& config) {
  using H = EstimatorHolder;
  auto holder = std::make_unique<H>();
  holder->object = std::make_unique<T>(config);
  crvios_estimator& v = holder->vtable;
  v.struct_size = sizeof(crvios_estimator);
  v.plugin_data = holder.get();
  v.destroy = [](const crvios_estimator* s) { delete static_cast<H*>(s->plugin_data); };
  v.param_count = [](const crvios_estimator* s) { return static_cast<uint32_t>(H::get(s)->params().size()); };
  v.param_info = [](const crvios_estimator* s, uint32_t i, crvios_param_info* out) {
    return H::get(s)->params().info(i, out);
  };
  v.param_get = [](const crvios_estimator* s, const char* id, double* out) { return H::get(s)->params().get(id, out); };
  v.param_set = [](const crvios_estimator* s, const char* id, double value) {
    Estimator* e = H::get(s);
    return guard(e, [&] { return e->set_param(id, value); });
  };
  v.start = [](const crvios_estimator* s) {
    Estimator* e = H::get(s);
    if (e->started()) return e->fail("start called twice", CRVIOS_ERR_BAD_STATE);
    return guard(e, [&] {
      const int32_t status = e->on_start();
      if (status >= 0) e->mark_started();
      return status;
    });
  };
  v.add_imu = [](const crvios_estimator* s, const crvios_imu_sample* sample) {
    Estimator* e = H::get(s);
    return guard(e, [&] { return e->checked_imu(sample); });
  };
  v.add_frame = [](const crvios_estimator* s, const crvios_frame* frame) {
    Estimator* e = H::get(s);
    return guard(e, [&] { return e->checked_frame(frame); });
  };
  v.get_state = [](const crvios_estimator* s, crvios_state* out) {
    Estimator* e = H::get(s);
    if (out == nullptr || out->struct_size == 0) return e->fail("bad state buffer");
    return guard(e, [&] {
      crvios_state full{};
      full.struct_size = sizeof full;
      full.q_w_i[3] = 1.0;
      const int32_t status = e->on_state(full);
      copy_out(full, out);
      return status;
    });
  };
  v.get_frame_stats = [](const crvios_estimator* s, crvios_frame_stats* out) {
    Estimator* e = H::get(s);
    if (out == nullptr || out->struct_size == 0) return e->fail("bad stats buffer");
    return guard(e, [&] {
      crvios_frame_stats full{};
      full.struct_size = sizeof full;
      const int32_t status = e->on_frame_stats(full);
      copy_out(full, out);
      return status;
    });
  };
  v.last_error = [](const crvios_estimator* s, char* buffer, uint32_t size) {
    return H::get(s)->copy_error(buffer, size);
  };
  v.get_extension = [](const crvios_estimator* s, const char* id) -> const void* {
    Estimator* e = H::get(s);
    if (id != nullptr && e->stage_table().size() > 0 && std::strcmp(id, CRVIOS_EXT_STAGE_TIMES) == 0)
      return stage_times_extension();
    if (id != nullptr && e->has_warm_start() && std::strcmp(id, CRVIOS_EXT_WARM_START) == 0)
      return warm_start_extension();
    if (id != nullptr && e->has_pose_first() && std::strcmp(id, CRVIOS_EXT_POSE_FIRST) == 0)
      return pose_first_extension();
    return e->on_extension(id);
  };
  return &holder.release()->vtable;
}

template <class T>
const crvios_policy* make_policy(const crvios_policy_config& config) {
  using H = Holder<crvios_policy, Policy>;
  auto holder = std::make_unique<H>();
  holder->object = std::make_unique<T>(config);
  crvios_policy& v = holder->vtable;
  v.struct_size = sizeof(crvios_policy);
  v.plugin_data = holder.get();
  v.destroy = [](const crvios_policy* s) { delete static_cast<H*>(s->plugin_data); };
  v.param_count = [](const crvios_policy* s) { return static_cast<uint32_t>(H::get(s)->params().size()); };
  v.param_info = [](const crvios_policy* s, uint32_t i, crvios_param_info* out) {
    return H::get(s)->params().info(i, out);
  };
  v.param_get = [](const crvios_policy* s, const char* id, double* out) { return H::get(s)->params().get(id, out); };
  v.param_set = [](const crvios_policy* s, const char* id, double value) {
    Policy* p = H::get(s);
    return guard(p, [&] { return p->set_param(id, value); });
  };
  v.start = [](const crvios_policy* s, const crvios_policy_context* context, crvios_decision* initial) {
    Policy* p = H::get(s);
    if (p->started()) return p->fail("start called twice", CRVIOS_ERR_BAD_STATE);
    if (context == nullptr || initial == nullptr) return p->fail("NULL context or decision");
    return guard(p, [&] {
      const int32_t status = p->on_start(*context, *initial);
      if (status >= 0) p->mark_started();
      return status;
    });
  };
  v.add_imu = [](const crvios_policy* s, const crvios_imu_sample* sample) {
    Policy* p = H::get(s);
    if (!p->started()) return p->fail("add_imu before start", CRVIOS_ERR_BAD_STATE);
    if (sample == nullptr) return p->fail("NULL IMU sample");
    for (int k = 0; k < 3; ++k)
      if (!std::isfinite(sample->gyro_i[k]) || !std::isfinite(sample->accel_i[k]))
        return p->fail("non-finite IMU sample");
    return guard(p, [&] { return p->on_imu(*sample); });
  };
  v.add_resource = [](const crvios_policy* s, const crvios_resource_sample* sample) {
    Policy* p = H::get(s);
    if (!p->started()) return p->fail("add_resource before start", CRVIOS_ERR_BAD_STATE);
    if (sample == nullptr || !std::isfinite(sample->core_usage_percent)) return p->fail("bad resource sample");
    return guard(p, [&] { return p->on_resource(*sample); });
  };
  v.decide = [](const crvios_policy* s, const crvios_frame_context* frame, crvios_decision* out) {
    Policy* p = H::get(s);
    if (!p->started()) return p->fail("decide before start", CRVIOS_ERR_BAD_STATE);
    if (frame == nullptr || out == nullptr) return p->fail("NULL frame context or decision");
    return guard(p, [&] { return p->on_decide(*frame, *out); });
  };
  v.frame_done = [](const crvios_policy* s, const crvios_frame_outcome* outcome) {
    Policy* p = H::get(s);
    if (!p->started()) return p->fail("frame_done before start", CRVIOS_ERR_BAD_STATE);
    if (outcome == nullptr) return p->fail("NULL outcome");
    return guard(p, [&] { return p->on_frame_done(*outcome); });
  };
  v.last_error = [](const crvios_policy* s, char* buffer, uint32_t size) { return H::get(s)->copy_error(buffer, size); };
  v.get_extension = [](const crvios_policy* s, const char* id) { return H::get(s)->on_extension(id); };
  return &holder.release()->vtable;
}

}  // namespace detail

/// One plugin of a library: its descriptor and how to create it.
struct PluginEntry {
  crvios_plugin_descriptor descriptor;
  const crvios_estimator* (*create_estimator)(const crvios_estimator_config&);
  const crvios_policy* (*create_policy)(const crvios_policy_config&);
};

struct DescriptorText {
  const char* id;
  const char* name;
  const char* version;
  const char* vendor;
  const char* description;
};

template <class T>
PluginEntry estimator_entry(DescriptorText d) {
  return PluginEntry{{sizeof(crvios_plugin_descriptor), CRVIOS_KIND_ESTIMATOR, d.id, d.name, d.version, d.vendor,
                      d.description},
                     &detail::make_estimator<T>,
                     nullptr};
}
template <class T>
PluginEntry policy_entry(DescriptorText d) {
  return PluginEntry{{sizeof(crvios_plugin_descriptor), CRVIOS_KIND_POLICY, d.id, d.name, d.version, d.vendor,
                      d.description},
                     nullptr,
                     &detail::make_policy<T>};
}

namespace detail {

/// The library table built from the plugin list; one per shared library
/// (the template parameter keeps each library's statics its own).
template <const std::vector<PluginEntry>& (*Plugins)()>
struct LibraryGlue {
  static const PluginEntry* find(const char* id, uint32_t kind) {
    if (id == nullptr) return nullptr;
    for (const PluginEntry& p : Plugins())
      if (p.descriptor.kind == kind && std::strcmp(p.descriptor.id, id) == 0) return &p;
    return nullptr;
  }
  static void write_error(char* error, uint32_t size, const std::string& what) {
    if (error != nullptr && size > 0) copy_string(what, error, size);
  }
  static const crvios_library* table() {
    static const crvios_library library = [] {
      crvios_library l{};
      l.struct_size = sizeof l;
      l.abi_version = CRVIOS_ABI_VERSION;
      l.init = [](const crvios_host*) -> int32_t { return CRVIOS_OK; };
      l.deinit = [] {};
      l.plugin_count = [] { return static_cast<uint32_t>(Plugins().size()); };
      l.plugin_descriptor = [](uint32_t i) -> const crvios_plugin_descriptor* {
        return i < Plugins().size() ? &Plugins()[i].descriptor : nullptr;
      };
      l.create_estimator = [](const char* id, const crvios_estimator_config* config, char* error,
                              uint32_t size) -> const crvios_estimator* {
        const PluginEntry* p = find(id, CRVIOS_KIND_ESTIMATOR);
        if (p == nullptr) return write_error(error, size, std::string("no estimator with id ") + (id ? id : "(null)")), nullptr;
        if (config == nullptr || config->calibration == nullptr || config->config_json == nullptr)
          return write_error(error, size, "NULL config or calibration"), nullptr;
        try {
          return p->create_estimator(*config);
        } catch (const std::exception& e) {
          write_error(error, size, e.what());
          return nullptr;
        }
      };
      l.create_policy = [](const char* id, const crvios_policy_config* config, char* error,
                           uint32_t size) -> const crvios_policy* {
        const PluginEntry* p = find(id, CRVIOS_KIND_POLICY);
        if (p == nullptr) return write_error(error, size, std::string("no policy with id ") + (id ? id : "(null)")), nullptr;
        if (config == nullptr || config->config_json == nullptr) return write_error(error, size, "NULL config"), nullptr;
        try {
          return p->create_policy(*config);
        } catch (const std::exception& e) {
          write_error(error, size, e.what());
          return nullptr;
        }
      };
      l.get_extension = [](const char*) -> const void* { return nullptr; };
      return l;
    }();
    return &library;
  }
  static int32_t entry(uint32_t host_min, uint32_t host_max, uint32_t* abi_spoken, const crvios_library** library) {
    if (abi_spoken == nullptr || library == nullptr) return CRVIOS_ERR_INVALID_ARGUMENT;
    *abi_spoken = CRVIOS_ABI_VERSION;
    if (host_min > CRVIOS_ABI_VERSION || host_max < CRVIOS_ABI_VERSION) {
      *library = nullptr;
      return CRVIOS_ERR_UNSUPPORTED;
    }
    *library = table();
    return CRVIOS_OK;
  }
};

}  // namespace detail
}  // namespace crvios::sdk

/// Defines the library's plugin list and its exported entry point. Use once
/// per shared library, at namespace scope, with PluginEntry values.
#define CRVIOS_LIBRARY(...)                                                                       \
  static const std::vector<crvios::sdk::PluginEntry>& crvios_sdk_plugins() {                     \
    static const std::vector<crvios::sdk::PluginEntry> plugins{__VA_ARGS__};                     \
    return plugins;                                                                               \
  }                                                                                               \
  extern "C" CRVIOS_EXPORT int32_t crvios_entry(uint32_t host_min, uint32_t host_max,             \
                                                uint32_t* abi_spoken, const crvios_library** lib) { \
    return crvios::sdk::detail::LibraryGlue<&crvios_sdk_plugins>::entry(host_min, host_max, abi_spoken, lib); \
  }

#endif  // CRVIOS_SDK_PLUGIN_HPP
