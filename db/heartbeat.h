// A run's heartbeat: a thread with its own connection that stamps runs.heartbeat_at every
// `interval` while the run is being written, so that a run whose process died (kill -9, the OOM
// killer, a lost machine) can be told from a live one by the age of its last heartbeat.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <string>
#include <thread>

namespace pcid::db {

class Heartbeat {
 public:
  Heartbeat(const std::string& db_path, std::int64_t run_id,
            std::chrono::milliseconds interval = std::chrono::seconds(5));
  ~Heartbeat();  // stops the thread
  Heartbeat(const Heartbeat&) = delete;
  Heartbeat& operator=(const Heartbeat&) = delete;

 private:
  void Loop(std::string db_path, std::int64_t run_id, std::chrono::milliseconds interval);
  std::mutex mu_;
  std::condition_variable cv_;
  bool stop_ = false;
  std::thread thread_;
};

}  // namespace pcid::db
