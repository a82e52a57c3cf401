#include "run/event_queue.hpp"

namespace crvios::run::detail {

namespace {
bool is_frame(const QueueItem& item) {
  return item.kind == QueueItem::Kind::Event && item.event.kind == SensorEvent::Kind::Frame;
}
}  // namespace

void EventQueue::push(QueueItem item) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (is_frame(item)) ++frames_waiting_;
    items_.push_back(std::move(item));
  }
  changed_.notify_all();
}

bool EventQueue::push_frame_or_lose(QueueItem item, size_t capacity) {
  bool accepted = false;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (frames_waiting_ < capacity) {
      item.depth = frames_waiting_;
      ++frames_waiting_;
      items_.push_back(std::move(item));
      accepted = true;
    } else {
      QueueItem lost;
      lost.kind = QueueItem::Kind::Lost;
      lost.event.kind = SensorEvent::Kind::Frame;
      lost.event.t_ns = item.event.t_ns;
      lost.event.frame_index = item.event.frame_index;
      lost.waiting = frames_waiting_;
      items_.push_back(std::move(lost));
    }
  }
  changed_.notify_all();
  return accepted;
}

bool EventQueue::push_frame_waiting(QueueItem item, size_t capacity) {
  {
    std::unique_lock<std::mutex> lock(mutex_);
    changed_.wait(lock, [&] { return aborted_ || frames_waiting_ < capacity; });
    if (aborted_) return false;
    ++frames_waiting_;
    items_.push_back(std::move(item));
  }
  changed_.notify_all();
  return true;
}

QueueItem EventQueue::pop() {
  QueueItem item;
  {
    std::unique_lock<std::mutex> lock(mutex_);
    changed_.wait(lock, [&] { return aborted_ || !items_.empty(); });
    if (aborted_) return QueueItem{};
    item = std::move(items_.front());
    items_.pop_front();
    if (is_frame(item)) --frames_waiting_;
  }
  changed_.notify_all();
  return item;
}

size_t EventQueue::frames_queued() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return frames_waiting_;
}

std::vector<int64_t> EventQueue::frame_times_until(const std::function<bool(int64_t)>& past, size_t cap) {
  std::unique_lock<std::mutex> lock(mutex_);
  std::vector<int64_t> times;
  changed_.wait(lock, [&] {
    times.clear();
    if (aborted_) return true;
    for (const QueueItem& item : items_) {
      if (item.kind == QueueItem::Kind::End) return true;
      if (!is_frame(item)) continue;
      if (past(item.event.t_ns)) return true;
      times.push_back(item.event.t_ns);
      if (times.size() >= cap) return true;
    }
    return false;
  });
  return times;
}

void EventQueue::abort() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    aborted_ = true;
  }
  changed_.notify_all();
}

bool EventQueue::aborted() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return aborted_;
}

}  // namespace crvios::run::detail
