// test_parallel.cpp - sim::parallel_for and sim::ThreadPool: coverage of [0, count), chunk
// sizes, serial small loops, exceptions, nesting, determinism across thread counts.
#include <algorithm>
#include <atomic>
#include <catch2/catch.hpp>
#include <chrono>
#include <cmath>
#include <mutex>
#include <set>
#include <stdexcept>
#include <thread>
#include <utility>
#include <vector>

#include "sim/parallel.h"

namespace {

using Range = std::pair<std::size_t, std::size_t>;

// Runs one loop through `run` and returns the ranges the body saw, sorted.
template <class Run>
std::vector<Range> ranges_of(Run&& run) {
  std::mutex m;
  std::vector<Range> seen;
  run([&](std::size_t b, std::size_t e) {
    std::lock_guard<std::mutex> lock(m);
    seen.push_back({b, e});
  });
  std::sort(seen.begin(), seen.end());
  return seen;
}

void check_partition(const std::vector<Range>& r, std::size_t count, std::size_t grain) {
  if (count == 0) {
    CHECK(r.empty());
    return;
  }
  REQUIRE(!r.empty());
  CHECK(r.front().first == 0);
  CHECK(r.back().second == count);
  for (std::size_t i = 0; i < r.size(); ++i) {
    CHECK(r[i].second - r[i].first >= std::min(grain, count));
    if (i > 0) CHECK(r[i].first == r[i - 1].second);
  }
}

}  // namespace

TEST_CASE("parallel_for covers 0 to count once, in chunks of at least grain", "[parallel]") {
  for (std::size_t count : {0u, 1u, 7u, 64u, 1000u, 1001u})
    for (std::size_t grain : {1u, 3u, 64u, 5000u}) {
      INFO("count " << count << " grain " << grain);
      check_partition(
          ranges_of([&](const sim::RangeBody& b) { sim::parallel_for(count, grain, b); }), count,
          grain);
      sim::ThreadPool pool(3);
      check_partition(
          ranges_of([&](const sim::RangeBody& b) { pool.parallel_for(count, grain, b); }), count,
          grain);
    }
}

TEST_CASE("parallel_for chunks are the same on any number of threads", "[parallel]") {
  const auto serial =
      ranges_of([](const sim::RangeBody& b) { sim::ThreadPool(1).parallel_for(103, 10, b); });
  REQUIRE(serial.size() == 10);
  CHECK(serial.back() == Range{90, 103});  // the remainder goes to the last chunk
  for (std::size_t t : {2u, 4u, 7u}) {
    sim::ThreadPool pool(t);
    CHECK(pool.threads() == t);
    CHECK(ranges_of([&](const sim::RangeBody& b) { pool.parallel_for(103, 10, b); }) == serial);
  }
  CHECK(ranges_of([](const sim::RangeBody& b) { sim::parallel_for(103, 10, b); }) == serial);
}

TEST_CASE("parallel_for with count <= grain runs once on the calling thread", "[parallel]") {
  const std::thread::id me = std::this_thread::get_id();
  int calls = 0;
  sim::parallel_for(50, 50, [&](std::size_t b, std::size_t e) {
    ++calls;
    CHECK(b == 0);
    CHECK(e == 50);
    CHECK(std::this_thread::get_id() == me);
  });
  CHECK(calls == 1);
  sim::ThreadPool pool(4);
  pool.parallel_for(0, 1, [&](std::size_t, std::size_t) { ++calls; });
  CHECK(calls == 1);
}

TEST_CASE("parallel_for uses several threads and gives the serial results", "[parallel]") {
  const std::size_t n = 20000;
  std::vector<double> serial(n), par(n), pooled(n);
  auto fill = [](std::vector<double>& out) {
    return [&out](std::size_t b, std::size_t e) {
      for (std::size_t i = b; i < e; ++i) out[i] = std::sin(0.001 * static_cast<double>(i)) * i;
    };
  };
  sim::ThreadPool(1).parallel_for(n, 100, fill(serial));
  sim::parallel_for(n, 100, fill(par));
  sim::ThreadPool pool(4);
  std::mutex m;
  std::set<std::thread::id> ids;
  pool.parallel_for(n, 100, [&](std::size_t b, std::size_t e) {
    fill(pooled)(b, e);
    {
      std::lock_guard<std::mutex> lock(m);
      ids.insert(std::this_thread::get_id());
    }
    std::this_thread::sleep_for(std::chrono::microseconds(200));  // let the others take chunks
  });
  CHECK(par == serial);
  CHECK(pooled == serial);
  CHECK(ids.size() > 1);
  CHECK(ids.size() <= 4);
}

TEST_CASE("parallel_for rethrows the body's exception and stops handing out chunks", "[parallel]") {
  std::atomic<int> started{0};
  auto body = [&](std::size_t b, std::size_t) {
    ++started;
    if (b == 0) throw std::runtime_error("chunk 0 failed");
    std::this_thread::sleep_for(std::chrono::microseconds(100));
  };
  CHECK_THROWS_WITH(sim::parallel_for(100000, 1, body), "chunk 0 failed");
  CHECK(started.load() < 100000);
  sim::ThreadPool pool(3);
  started = 0;
  CHECK_THROWS_WITH(pool.parallel_for(100000, 1, body), "chunk 0 failed");
  CHECK(started.load() < 100000);
  // The pool still works after a failed loop.
  std::atomic<std::size_t> sum{0};
  pool.parallel_for(1000, 7, [&](std::size_t b, std::size_t e) { sum += e - b; });
  CHECK(sum.load() == 1000);
}

TEST_CASE("parallel_for called from a body runs serially and completes", "[parallel]") {
  sim::ThreadPool pool(3);
  std::atomic<std::size_t> total{0};
  pool.parallel_for(8, 1, [&](std::size_t, std::size_t) {
    const std::thread::id me = std::this_thread::get_id();
    pool.parallel_for(100, 10, [&](std::size_t b, std::size_t e) {
      CHECK(std::this_thread::get_id() == me);
      total += e - b;
    });
    sim::parallel_for(100, 10, [&](std::size_t b, std::size_t e) { total += e - b; });
  });
  CHECK(total.load() == 8 * 200);
}

TEST_CASE("ThreadPool serves loops from several calling threads", "[parallel]") {
  sim::ThreadPool pool(3);
  std::atomic<std::size_t> total{0};
  std::vector<std::thread> callers;
  for (int c = 0; c < 4; ++c)
    callers.emplace_back([&] {
      for (int r = 0; r < 20; ++r)
        pool.parallel_for(500, 5, [&](std::size_t b, std::size_t e) { total += e - b; });
    });
  for (auto& t : callers) t.join();
  CHECK(total.load() == 4u * 20u * 500u);
  CHECK(sim::hardware_threads() >= 1);
  CHECK(sim::ThreadPool(0).threads() == sim::hardware_threads());
}
