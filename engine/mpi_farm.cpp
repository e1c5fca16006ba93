// The MPI farm (engine/mpi_farm.hpp), compiled when CMake finds MPI (NW_HAVE_MPI).
//
// Messages (one tag; the first byte is the kind; integers and doubles as engine/wire.hpp writes them):
//   hello     worker -> 0   magic, a probe double, threads, host name
//   setup     0 -> worker   the session's setup bytes
//   setup_ack worker -> 0   ok (1/0), error message
//   task      0 -> worker   task id, the task's bytes
//   result    worker -> 0   task id, ok (1/0), the result's bytes or the error message
//   end       0 -> worker   (nothing): finish and finalise
// All sends are nonblocking with their buffers kept until done, so two ranks sending to each other
// can never wait on each other. MPI's order between one pair of ranks keeps a setup ahead of the
// tasks that follow it. An idle dispatcher polls (Backoff): a message waits at most 250 us.
#include "engine/mpi_farm.hpp"

#include <mpi.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <exception>
#include <iostream>
#include <list>
#include <mutex>
#include <thread>
#include <unordered_map>

#include <unistd.h>

#include <fmt/format.h>

#include "engine/wire.hpp"
#include "model/ode_world.hpp"

namespace nw::engine {

namespace {

constexpr int kTag = 2727;
enum Kind : char { kHello = 1, kSetup, kSetupAck, kTask, kResult, kEnd };
constexpr std::uint64_t kMagic = 0x316d7261667766ull;  // "fwfarm1"
constexpr double kProbe = -0.1234567890123456789;       // its bytes show how a rank stores doubles

void check(int rc, const char* what) {
  if (rc == MPI_SUCCESS) return;
  char text[MPI_MAX_ERROR_STRING];
  int n = 0;
  MPI_Error_string(rc, text, &n);
  throw MpiError(fmt::format("MPI: {} failed: {}", what, std::string(text, static_cast<std::size_t>(n))));
}

// A message: its kind byte followed by the fields.
std::string with_kind(Kind kind, const std::string& body) {
  std::string m(1, kind);
  m += body;
  return m;
}

// Sends in flight: each buffer lives until MPI says it went.
class Outbox {
 public:
  void send(int dest, std::string bytes) {
    auto p = std::make_unique<Pending>();
    p->bytes = std::move(bytes);
    check(MPI_Isend(p->bytes.data(), static_cast<int>(p->bytes.size()), MPI_BYTE, dest, kTag, MPI_COMM_WORLD, &p->req),
          "MPI_Isend");
    pending_.push_back(std::move(p));
  }
  // true if a send completed
  bool progress() {
    bool any = false;
    for (auto it = pending_.begin(); it != pending_.end();) {
      int done = 0;
      check(MPI_Test(&(*it)->req, &done, MPI_STATUS_IGNORE), "MPI_Test");
      if (done) {
        it = pending_.erase(it);
        any = true;
      } else {
        ++it;
      }
    }
    return any;
  }
  void flush() {
    for (auto& p : pending_) check(MPI_Wait(&p->req, MPI_STATUS_IGNORE), "MPI_Wait");
    pending_.clear();
  }

 private:
  struct Pending {
    std::string bytes;
    MPI_Request req{};
  };
  std::list<std::unique_ptr<Pending>> pending_;
};

// Receives a waiting message, if any: its source and bytes.
bool try_receive(int& source, std::string& bytes) {
  int flag = 0;
  MPI_Status st;
  check(MPI_Iprobe(MPI_ANY_SOURCE, kTag, MPI_COMM_WORLD, &flag, &st), "MPI_Iprobe");
  if (!flag) return false;
  int n = 0;
  check(MPI_Get_count(&st, MPI_BYTE, &n), "MPI_Get_count");
  source = st.MPI_SOURCE;
  bytes.assign(static_cast<std::size_t>(n), '\0');
  check(MPI_Recv(bytes.data(), n, MPI_BYTE, source, kTag, MPI_COMM_WORLD, MPI_STATUS_IGNORE), "MPI_Recv");
  return true;
}

std::string receive_from(int source) {
  MPI_Status st;
  check(MPI_Probe(source, kTag, MPI_COMM_WORLD, &st), "MPI_Probe");
  int n = 0;
  check(MPI_Get_count(&st, MPI_BYTE, &n), "MPI_Get_count");
  std::string bytes(static_cast<std::size_t>(n), '\0');
  check(MPI_Recv(bytes.data(), n, MPI_BYTE, source, kTag, MPI_COMM_WORLD, MPI_STATUS_IGNORE), "MPI_Recv");
  return bytes;
}

void send_blocking(int dest, const std::string& bytes) {
  check(MPI_Send(bytes.data(), static_cast<int>(bytes.size()), MPI_BYTE, dest, kTag, MPI_COMM_WORLD), "MPI_Send");
}

char kind_of(const std::string& m) { return m.empty() ? 0 : m[0]; }
std::string body_of(const std::string& m) { return m.size() > 1 ? m.substr(1) : std::string(); }

// How a dispatcher waits when a round did nothing: a few yields, then sleeps of 20 us doubling up to
// 250 us (the bound on the delay in noticing a message; an idle rank's polling then costs about 1 %
// of a core), cut short by its condition variable.
class Backoff {
 public:
  void reset() { idle_ = 0; }
  void wait(std::unique_lock<std::mutex>& lock, std::condition_variable& cv) {
    ++idle_;
    if (idle_ <= 16) {
      lock.unlock();
      std::this_thread::yield();
      lock.lock();
      return;
    }
    const int us = std::min(250, 20 << std::min<std::size_t>(4, (idle_ - 16) / 4));
    cv.wait_for(lock, std::chrono::microseconds(us));
  }

 private:
  std::size_t idle_ = 0;
};

std::size_t thread_count(std::size_t threads) {
  return threads ? threads : std::max(1u, std::thread::hardware_concurrency());
}

}  // namespace

struct MpiFarm::Impl {
  struct Batch {
    std::vector<std::string> tasks, results;
    std::vector<std::exception_ptr> errors;
    std::size_t remaining = 0;
    std::condition_variable done;
  };
  struct Item {
    Batch* batch;
    std::size_t index;
  };
  struct Session {
    std::string setup;
    int acks_left = 0;
    bool sent = false, done = false;
    std::string error;
  };

  MpiSessionFactory factory;
  int rank = 0, size = 1;
  std::size_t threads = 1;
  std::vector<std::size_t> caps;  // threads per rank

  std::mutex m;
  std::condition_variable work_cv, dispatch_cv, session_cv;
  std::shared_ptr<const MpiHandler> handler;
  bool stopping = false;
  std::string broken;  // the dispatcher's failure: nothing runs any more
  MpiFarmStats stats;

  // rank 0
  std::deque<Item> queue, remote_queue;
  std::unordered_map<std::uint64_t, Item> in_flight;
  std::vector<std::size_t> load;  // tasks in flight per rank
  Session* session = nullptr;
  std::vector<std::thread> local;
  std::thread dispatcher;

  // workers
  std::deque<std::pair<std::uint64_t, std::string>> tasks;  // id, bytes
  std::deque<std::string> replies;                           // result messages ready to go

  // ---- rank 0 ----
  void finish_item(const Item& it, std::string result, std::exception_ptr error) {  // m held
    if (error)
      it.batch->errors[it.index] = error;
    else
      it.batch->results[it.index] = std::move(result);
    if (--it.batch->remaining == 0) it.batch->done.notify_all();
  }

  void local_loop() {
    model::ode_thread_init();
    std::unique_lock<std::mutex> lock(m);
    for (;;) {
      work_cv.wait(lock, [this] { return stopping || !queue.empty(); });
      if (queue.empty()) return;
      const Item it = queue.front();
      queue.pop_front();
      const auto h = handler;
      lock.unlock();
      std::string out;
      std::exception_ptr error;
      try {
        if (!h) throw MpiError("MPI farm: a task before any session");
        out = (*h)(it.batch->tasks[it.index]);
      } catch (...) {
        error = std::current_exception();
      }
      lock.lock();
      ++stats.local_tasks;
      finish_item(it, std::move(out), error);
    }
  }

  void on_message(int src, const std::string& msg) {
    wire::Reader r(msg, 1);
    if (kind_of(msg) == kResult) {
      const std::uint64_t id = r.u64();
      const bool ok = r.u64() == 1;
      std::string payload = r.str();
      std::lock_guard<std::mutex> lock(m);
      const auto found = in_flight.find(id);
      if (found == in_flight.end()) throw MpiError(fmt::format("MPI farm: rank {} returned an unknown task {}", src, id));
      const Item it = found->second;
      in_flight.erase(found);
      --load[static_cast<std::size_t>(src)];
      stats.result_message_bytes += msg.size();
      finish_item(it, ok ? std::move(payload) : std::string(),
                  ok ? nullptr : std::make_exception_ptr(MpiError(fmt::format("rank {}: {}", src, payload))));
    } else if (kind_of(msg) == kSetupAck) {
      const bool ok = r.u64() == 1;
      const std::string why = r.str();
      std::lock_guard<std::mutex> lock(m);
      if (!session) throw MpiError(fmt::format("MPI farm: rank {} acknowledged a setup never sent", src));
      if (!ok && session->error.empty()) session->error = fmt::format("rank {}: {}", src, why);
      if (--session->acks_left == 0) {
        session->done = true;
        session = nullptr;
        session_cv.notify_all();
      }
    } else {
      throw MpiError(fmt::format("MPI farm: unexpected message kind {} from rank {}", int(kind_of(msg)), src));
    }
  }

  void dispatch_loop() {
    Outbox out;
    Backoff idle;
    std::uint64_t next_id = 0;
    try {
      for (;;) {
        std::vector<std::pair<int, std::string>> sends;
        {
          std::unique_lock<std::mutex> lock(m);
          if (stopping && in_flight.empty() && !session) break;
          if (session && !session->sent && in_flight.empty()) {
            for (int r = 1; r < size; ++r) sends.emplace_back(r, with_kind(kSetup, session->setup));
            stats.setup_message_bytes = session->setup.size() + 1;
            session->sent = true;
          }
          for (int r = 1; r < size && !session; ++r) {
            while (load[static_cast<std::size_t>(r)] < caps[static_cast<std::size_t>(r)]) {
              std::deque<Item>& q = remote_queue.empty() ? queue : remote_queue;
              if (q.empty()) break;
              const Item it = q.front();
              q.pop_front();
              const std::uint64_t id = next_id++;
              in_flight.emplace(id, it);
              ++load[static_cast<std::size_t>(r)];
              wire::Writer w;
              w.u64(id);
              sends.emplace_back(r, with_kind(kTask, w.bytes() + it.batch->tasks[it.index]));
              ++stats.remote_tasks;
              stats.task_message_bytes += sends.back().second.size();
            }
          }
        }
        bool busy = !sends.empty();
        for (auto& [dest, bytes] : sends) out.send(dest, std::move(bytes));
        busy |= out.progress();
        int src = 0;
        std::string msg;
        while (try_receive(src, msg)) {
          busy = true;
          on_message(src, msg);
        }
        if (busy) {
          idle.reset();
        } else {
          std::unique_lock<std::mutex> lock(m);
          idle.wait(lock, dispatch_cv);
        }
      }
      for (int r = 1; r < size; ++r) out.send(r, std::string(1, kEnd));
      out.flush();
    } catch (const std::exception& e) {
      fail_all(e.what());
    }
  }

  // The dispatcher failed: every task waiting or in flight fails with its error; later batches too.
  void fail_all(const std::string& why) {
    std::lock_guard<std::mutex> lock(m);
    broken = why;
    const auto error = std::make_exception_ptr(MpiError(why));
    for (auto& [id, it] : in_flight) finish_item(it, {}, error);
    in_flight.clear();
    for (auto* q : {&queue, &remote_queue}) {
      for (const auto& it : *q) finish_item(it, {}, error);
      q->clear();
    }
    if (session) {
      session->error = why;
      session->done = true;
      session = nullptr;
    }
    session_cv.notify_all();
  }

  // ---- workers ----
  void pool_loop() {
    model::ode_thread_init();
    std::unique_lock<std::mutex> lock(m);
    for (;;) {
      work_cv.wait(lock, [this] { return stopping || !tasks.empty(); });
      if (tasks.empty()) return;
      auto [id, bytes] = std::move(tasks.front());
      tasks.pop_front();
      const auto h = handler;
      lock.unlock();
      bool ok = true;
      std::string out;
      try {
        if (!h) throw MpiError("a task before any session");
        out = (*h)(bytes);
      } catch (const std::exception& e) {
        ok = false;
        out = e.what();
      } catch (...) {
        ok = false;
        out = "unknown exception";
      }
      wire::Writer w;
      w.u64(id).u64(ok ? 1 : 0).str(out);
      lock.lock();
      replies.push_back(with_kind(kResult, w.bytes()));
      dispatch_cv.notify_one();
    }
  }

  void serve() {
    for (std::size_t i = 0; i < threads; ++i) local.emplace_back([this] { pool_loop(); });
    Outbox out;
    Backoff idle;
    bool ended = false;
    while (!ended) {
      std::deque<std::string> ready;
      {
        std::lock_guard<std::mutex> lock(m);
        ready.swap(replies);
      }
      bool busy = !ready.empty();
      for (auto& bytes : ready) out.send(0, std::move(bytes));
      busy |= out.progress();
      int src = 0;
      std::string msg;
      while (!ended && try_receive(src, msg)) {
        busy = true;
        if (src != 0) throw MpiError(fmt::format("a message from rank {} (only rank 0 sends to workers)", src));
        if (kind_of(msg) == kTask) {
          wire::Reader r(msg, 1);
          const std::uint64_t id = r.u64();
          std::lock_guard<std::mutex> lock(m);
          tasks.emplace_back(id, msg.substr(1 + sizeof(std::uint64_t)));
          work_cv.notify_one();
        } else if (kind_of(msg) == kSetup) {
          wire::Writer w;
          try {
            auto h = std::make_shared<const MpiHandler>(factory(body_of(msg)));
            std::lock_guard<std::mutex> lock(m);
            handler = std::move(h);
            w.u64(1).str("");
          } catch (const std::exception& e) {
            w.u64(0).str(e.what());
          }
          out.send(0, with_kind(kSetupAck, w.bytes()));
        } else if (kind_of(msg) == kEnd) {
          ended = true;
        } else {
          throw MpiError(fmt::format("unexpected message kind {} from rank 0", int(kind_of(msg))));
        }
      }
      if (busy) {
        idle.reset();
      } else {
        std::unique_lock<std::mutex> lock(m);
        idle.wait(lock, dispatch_cv);
      }
    }
    {
      std::lock_guard<std::mutex> lock(m);
      stopping = true;
    }
    work_cv.notify_all();
    for (auto& t : local) t.join();
    local.clear();
    out.flush();
  }
};

bool mpi_available() { return true; }

MpiFarm::MpiFarm(std::size_t threads, MpiSessionFactory factory) : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  s.factory = std::move(factory);
  s.threads = thread_count(threads);
  int initialised = 0;
  MPI_Initialized(&initialised);
  if (initialised) throw MpiError("MPI is initialised already (one MPI farm per process)");
  int provided = 0;
  check(MPI_Init_thread(nullptr, nullptr, MPI_THREAD_SERIALIZED, &provided), "MPI_Init_thread");
  if (provided < MPI_THREAD_SERIALIZED) {
    MPI_Finalize();
    throw MpiError(fmt::format("this MPI provides thread level {} only; the MPI farm needs MPI_THREAD_SERIALIZED ({}) "
                               "(its dispatcher thread makes the MPI calls)",
                               provided, static_cast<int>(MPI_THREAD_SERIALIZED)));
  }
  MPI_Comm_set_errhandler(MPI_COMM_WORLD, MPI_ERRORS_RETURN);
  MPI_Comm_rank(MPI_COMM_WORLD, &s.rank);
  MPI_Comm_size(MPI_COMM_WORLD, &s.size);
  if (s.rank != 0) {
    char host[256] = {};
    ::gethostname(host, sizeof host - 1);
    wire::Writer w;
    w.u64(kMagic).f64(kProbe).u64(s.threads).str(host);
    send_blocking(0, with_kind(kHello, w.bytes()));
    return;
  }
  s.caps.assign(static_cast<std::size_t>(s.size), 0);
  s.caps[0] = s.threads;
  s.load.assign(static_cast<std::size_t>(s.size), 0);
  std::string problem;
  for (int r = 1; r < s.size; ++r) {
    const std::string msg = receive_from(r);
    wire::Reader rd(msg, 1);
    if (kind_of(msg) != kHello || rd.u64() != kMagic) {
      problem = fmt::format("rank {} is not a neurowalk MPI farm worker of this version", r);
      continue;
    }
    const double probe = rd.f64();
    if (std::memcmp(&probe, &kProbe, sizeof probe) != 0)
      problem = fmt::format("rank {} stores numbers differently from rank 0 (the farm needs one machine type)", r);
    s.caps[static_cast<std::size_t>(r)] = static_cast<std::size_t>(rd.u64());
  }
  if (!problem.empty()) {
    for (int r = 1; r < s.size; ++r) send_blocking(r, std::string(1, kEnd));
    MPI_Finalize();
    throw MpiError(problem);
  }
  for (std::size_t i = 0; i < s.threads; ++i) s.local.emplace_back([&s] { s.local_loop(); });
  s.dispatcher = std::thread([&s] { s.dispatch_loop(); });
}

MpiFarm::~MpiFarm() {
  Impl& s = *impl_;
  bool broken = false;
  if (s.rank == 0) {
    {
      std::lock_guard<std::mutex> lock(s.m);
      s.stopping = true;
    }
    s.dispatch_cv.notify_all();
    s.work_cv.notify_all();
    if (s.dispatcher.joinable()) s.dispatcher.join();
    for (auto& t : s.local) t.join();
    broken = !s.broken.empty();
  }
  if (broken) {
    std::cerr << "neurowalk: MPI farm: " << s.broken << "; aborting the MPI job\n";
    MPI_Abort(MPI_COMM_WORLD, 1);
  }
  MPI_Finalize();
}

int MpiFarm::rank() const { return impl_->rank; }
int MpiFarm::ranks() const { return impl_->size; }

void MpiFarm::serve() {
  if (impl_->rank == 0) throw MpiError("MpiFarm::serve is for the worker ranks");
  try {
    impl_->serve();
  } catch (const std::exception& e) {
    std::cerr << "neurowalk: MPI rank " << impl_->rank << ": error: " << e.what() << "; aborting the MPI job\n";
    MPI_Abort(MPI_COMM_WORLD, 1);
  }
}

void MpiFarm::start_session(const std::string& setup) {
  Impl& s = *impl_;
  if (s.rank != 0) throw MpiError("MpiFarm::start_session is for rank 0");
  auto h = std::make_shared<const MpiHandler>(s.factory(setup));
  std::unique_lock<std::mutex> lock(s.m);
  if (!s.broken.empty()) throw MpiError(s.broken);
  s.handler = std::move(h);
  if (s.size == 1) return;
  Impl::Session session;
  session.setup = setup;
  session.acks_left = s.size - 1;
  s.session = &session;
  s.dispatch_cv.notify_all();
  s.session_cv.wait(lock, [&] { return session.done; });
  if (!session.error.empty()) throw MpiError("starting the MPI farm's session: " + session.error);
}

std::vector<std::string> MpiFarm::run(std::vector<std::string> tasks, bool remote_only) {
  Impl& s = *impl_;
  if (s.rank != 0) throw MpiError("MpiFarm::run is for rank 0");
  if (tasks.empty()) return {};
  if (remote_only && s.size == 1) throw MpiError("MpiFarm::run: remote_only with no worker rank");
  Impl::Batch batch;
  batch.tasks = std::move(tasks);
  batch.results.resize(batch.tasks.size());
  batch.errors.resize(batch.tasks.size());
  {
    std::unique_lock<std::mutex> lock(s.m);
    if (!s.broken.empty()) throw MpiError(s.broken);
    batch.remaining = batch.tasks.size();
    for (std::size_t i = 0; i < batch.tasks.size(); ++i) (remote_only ? s.remote_queue : s.queue).push_back({&batch, i});
    if (!remote_only) s.work_cv.notify_all();
    s.dispatch_cv.notify_all();
    batch.done.wait(lock, [&] { return batch.remaining == 0; });
  }
  for (const auto& e : batch.errors)
    if (e) std::rethrow_exception(e);
  return std::move(batch.results);
}

std::size_t MpiFarm::slots() const {
  std::size_t n = 0;
  for (std::size_t c : impl_->caps) n += c;
  return impl_->rank == 0 ? n : impl_->threads;
}

std::vector<std::size_t> MpiFarm::rank_threads() const { return impl_->caps; }

MpiFarmStats MpiFarm::stats() const {
  std::lock_guard<std::mutex> lock(impl_->m);
  return impl_->stats;
}

}  // namespace nw::engine
