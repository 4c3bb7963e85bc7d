// Crash recovery for real: a child process records full-rate chunks and is killed with SIGKILL
// mid-recording. The next open must mark the run aborted, keep every committed chunk bit-exact
// and leave a database that passes PRAGMA integrity_check.
#include "db/errors.hpp"
#include "db/store.hpp"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <random>

namespace {

constexpr std::size_t kChannels = 24;
constexpr std::int64_t kChunkSamples = 2000;  // 100 ms at 20 kHz
constexpr std::int64_t kPeriodNs = 50000;

std::vector<float> chunk_data(std::int64_t index) {
  std::mt19937 rng(static_cast<unsigned>(index * 7919 + 17));
  std::uniform_real_distribution<float> u(-3e-4f, 3e-4f);
  std::vector<float> v(kChannels * kChunkSamples);
  for (auto& x : v) x = u(rng);
  return v;
}

bool write_all(int fd, const void* p, std::size_t n) {
  const auto* b = static_cast<const char*>(p);
  while (n > 0) {
    const ssize_t w = ::write(fd, b, n);
    if (w <= 0) return false;
    b += w;
    n -= static_cast<std::size_t>(w);
  }
  return true;
}

bool read_all(int fd, void* p, std::size_t n) {
  auto* b = static_cast<char*>(p);
  while (n > 0) {
    const ssize_t r = ::read(fd, b, n);
    if (r <= 0) return false;
    b += r;
    n -= static_cast<std::size_t>(r);
  }
  return true;
}

// The child: records until killed. Reports the run id, then after each flush the index of the
// last chunk known to be committed.
[[noreturn]] void child_records(const std::filesystem::path& path, int fd) {
  try {
    db::Store store(path);
    db::RunStart s;
    s.kind = "liftup";
    s.sample_rate_hz = 20000.0;
    s.started_ns = 0;
    s.software_version = "crash-test";
    for (std::size_t c = 0; c < kChannels; ++c) {
      std::string name = "c";  // (not "c" + ...: GCC 12 raises a false -Wrestrict on that)
      name += std::to_string(c);
      s.channels.push_back({name, "m"});
    }
    const std::int64_t run_id = store.begin_run(s).id;
    if (!write_all(fd, &run_id, sizeof run_id)) ::_exit(2);
    for (std::int64_t k = 0; k < 100000; ++k) {
      db::ChunkInput c;
      c.first_sample = k * kChunkSamples;
      c.t0_ns = k * kChunkSamples * kPeriodNs;
      c.count = kChunkSamples;
      c.data = chunk_data(k);
      store.append_chunk(run_id, std::move(c));
      if (k % 3 == 2) {
        store.flush();
        if (!write_all(fd, &k, sizeof k)) ::_exit(2);
      }
    }
  } catch (...) {
    ::_exit(3);
  }
  ::_exit(4);  // never killed: the parent failed to kill us
}

TEST(CrashRecovery, KillNineMidRecordingKeepsCommittedChunksAndAbortsTheRun) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("bc_db_crash_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const auto path = dir / "store.sqlite";

  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    ::close(fds[0]);
    child_records(path, fds[1]);
  }
  ::close(fds[1]);
  std::int64_t run_id = 0;
  ASSERT_TRUE(read_all(fds[0], &run_id, sizeof run_id));
  std::int64_t committed = -1;
  while (committed < 40) {
    ASSERT_TRUE(read_all(fds[0], &committed, sizeof committed)) << "child died early";
  }
  // The child keeps appending (and committing) while we kill it.
  ASSERT_EQ(::kill(pid, SIGKILL), 0);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFSIGNALED(status)) << "child exited with " << WEXITSTATUS(status);
  EXPECT_EQ(WTERMSIG(status), SIGKILL);
  ::close(fds[0]);

  {
    db::Store store(path);
    EXPECT_EQ(store.integrity_check(), "ok");
    EXPECT_EQ(store.recovered_run_ids(), std::vector<std::int64_t>{run_id});
    const auto run = store.get_run(run_id);
    EXPECT_EQ(run.status, "aborted");
    const auto chunks = store.read_chunks(run_id);
    // Every chunk reported committed is there; any later ones that made it are whole.
    ASSERT_GE(static_cast<std::int64_t>(chunks.size()), committed + 1);
    for (std::size_t i = 0; i < chunks.size(); ++i) {
      const auto k = static_cast<std::int64_t>(i);
      ASSERT_EQ(chunks[i].first_sample, k * kChunkSamples);
      ASSERT_EQ(chunks[i].count, kChunkSamples);
      const auto expected = chunk_data(k);
      ASSERT_EQ(chunks[i].data.size(), expected.size());
      ASSERT_EQ(std::memcmp(chunks[i].data.data(), expected.data(), expected.size() * 4), 0)
          << "chunk " << k << " differs";
    }
    EXPECT_EQ(run.sample_count, static_cast<std::int64_t>(chunks.size()) * kChunkSamples);
    EXPECT_EQ(run.ended_ns, (static_cast<std::int64_t>(chunks.size()) * kChunkSamples - 1) * kPeriodNs);
    db::EventQuery q;
    q.kind = "recovery";
    const auto events = store.list_events(q);
    ASSERT_EQ(events.events.size(), 1u);
    EXPECT_EQ(events.events[0].run_id, run_id);
    // Decimated reads over the recovered data work.
    db::SampleQuery sq;
    sq.channels = {"c0", "c23"};
    sq.max_points = 1000;
    const auto series = store.read_samples(run_id, sq);
    EXPECT_EQ(series.samples_in_range, run.sample_count);
    std::printf("killed after >= %lld committed chunks; %zu chunks recovered\n",
                static_cast<long long>(committed + 1), chunks.size());
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
