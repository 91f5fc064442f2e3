// filter.cpp - vector copies of the neighbour-search kernels of compute_velocities (crowd.cpp;
// the scalar references are inline in crowd_internal.h): one pass over a candidate list or
// block that splits it by squared distance, the gather of the neighbours' relative positions
// and velocities for the half-plane batch, and the bound of the search from the previous
// neighbours. The AVX2 copies take 4 entries per iteration (positions by id in 16-byte loads,
// compress-stores through permutation tables) and are chosen once, where the CPU has AVX2.
// They write the same values in the same order as the scalar ones (no FMA; tests compare
// them). In the 1,000-agent circle's jam they cut the instructions per step by about a
// quarter. The positions are read with plain loads, not the AVX2 gather instructions: on this
// project's machine the gathers made the jam's steps about 10 % slower.
#include <cstdint>

#include "crowd_internal.h"

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#include <immintrin.h>
#define SIM_HAVE_AVX2_FILTER 1
#endif

namespace sim::detail {

#ifdef SIM_HAVE_AVX2_FILTER
namespace {
// For a 4-bit lane mask: the set lanes first, in order. kShuf: bytes for _mm_shuffle_epi8 on
// four 32-bit lanes; kPerm: 32-bit indices for _mm256_permutevar8x32_epi32 on four doubles.
struct Tables {
  alignas(16) std::uint8_t shuf[16][16];
  alignas(32) std::uint32_t perm[16][8];
  std::uint8_t pop[16];
};
constexpr Tables make_tables() {
  Tables t{};
  for (int m = 0; m < 16; ++m) {
    int k = 0;
    for (int lane = 0; lane < 4; ++lane) {
      if (!(m & (1 << lane))) continue;
      for (int b = 0; b < 4; ++b) t.shuf[m][4 * k + b] = static_cast<std::uint8_t>(4 * lane + b);
      t.perm[m][2 * k] = static_cast<std::uint32_t>(2 * lane);
      t.perm[m][2 * k + 1] = static_cast<std::uint32_t>(2 * lane + 1);
      ++k;
    }
    t.pop[m] = static_cast<std::uint8_t>(k);
    for (int r = k; r < 4; ++r) {  // unused lanes: anything (they are overwritten or past the end)
      for (int b = 0; b < 4; ++b) t.shuf[m][4 * r + b] = static_cast<std::uint8_t>(b);
      t.perm[m][2 * r] = 0;
      t.perm[m][2 * r + 1] = 1;
    }
  }
  return t;
}
constexpr Tables kT = make_tables();

__attribute__((target("avx2"))) inline void put_ids(std::uint32_t* dst, __m128i ids, int m) {
  const __m128i s = _mm_load_si128(reinterpret_cast<const __m128i*>(kT.shuf[m]));
  _mm_storeu_si128(reinterpret_cast<__m128i*>(dst), _mm_shuffle_epi8(ids, s));
}
__attribute__((target("avx2"))) inline void put_d(double* dst, __m256d d, int m) {
  const __m256i s = _mm256_load_si256(reinterpret_cast<const __m256i*>(kT.perm[m]));
  _mm256_storeu_pd(dst,
                   _mm256_castsi256_pd(_mm256_permutevar8x32_epi32(_mm256_castpd_si256(d), s)));
}

// Four candidates of a kept list (ids j, squared distances d) into the outputs of ListSplit.
__attribute__((target("avx2"))) inline void split4(__m128i j, __m256d d, __m256d csq, __m256d ksq,
                                                   __m128i vs, std::uint32_t* ct, std::uint32_t* cj,
                                                   double* cd, std::uint32_t* out,
                                                   std::uint32_t* nc, std::uint32_t* nr,
                                                   std::uint32_t* no) {
  const int mi = _mm256_movemask_pd(_mm256_cmp_pd(d, ksq, _CMP_LT_OQ));
  const int mc = _mm256_movemask_pd(_mm256_cmp_pd(d, csq, _CMP_LT_OQ)) &
                 _mm_movemask_ps(_mm_castsi128_ps(_mm_cmpgt_epi32(j, vs)));
  put_ids(ct + *nc, j, mc);
  *nc += kT.pop[mc];
  put_ids(cj + *nr, j, mi);
  put_d(cd + *nr, d, mi);
  *nr += kT.pop[mi];
  put_ids(out + *no, j, mi ^ 15);
  *no += kT.pop[mi ^ 15];
}

// x and y of the 4 points v[ix[0..4)]: four 16-byte loads and two unpacks (cheaper here than
// two 4-lane gathers; the same values).
template <typename I>
__attribute__((target("avx2"))) inline void load_xy4(const Vec2* v, const I* ix, __m256d* x,
                                                     __m256d* y) {
  const __m256d a = _mm256_insertf128_pd(_mm256_castpd128_pd256(_mm_loadu_pd(&v[ix[0]].x)),
                                         _mm_loadu_pd(&v[ix[2]].x), 1);  // x0 y0 x2 y2
  const __m256d b = _mm256_insertf128_pd(_mm256_castpd128_pd256(_mm_loadu_pd(&v[ix[1]].x)),
                                         _mm_loadu_pd(&v[ix[3]].x), 1);  // x1 y1 x3 y3
  *x = _mm256_unpacklo_pd(a, b);
  *y = _mm256_unpackhi_pd(a, b);
}

__attribute__((target("avx2"))) FilterCounts filter_list_avx2(const std::uint32_t* list,
                                                              std::uint32_t len, const Vec2* pos,
                                                              Vec2 p, double contact_sq,
                                                              double keep_sq, std::uint32_t self,
                                                              std::uint32_t* ct, std::uint32_t* cj,
                                                              double* cd, std::uint32_t* out) {
  std::uint32_t nc = 0, nr = 0, no = 0;
  const __m256d px = _mm256_set1_pd(p.x), py = _mm256_set1_pd(p.y);
  const __m256d csq = _mm256_set1_pd(contact_sq), ksq = _mm256_set1_pd(keep_sq);
  const __m128i vs = _mm_set1_epi32(static_cast<int>(self));
  std::uint32_t t = 0;
  for (; t + 4 <= len; t += 4) {
    const __m128i j = _mm_loadu_si128(reinterpret_cast<const __m128i*>(list + t));
    __m256d qx, qy;
    load_xy4(pos, list + t, &qx, &qy);
    const __m256d ex = _mm256_sub_pd(qx, px);
    const __m256d ey = _mm256_sub_pd(qy, py);
    const __m256d d = _mm256_add_pd(_mm256_mul_pd(ex, ex), _mm256_mul_pd(ey, ey));
    split4(j, d, csq, ksq, vs, ct, cj, cd, out, &nc, &nr, &no);
  }
  const FilterCounts r = filter_list_scalar(list + t, len - t, pos, p, contact_sq, keep_sq, self,
                                            ct + nc, cj + nr, cd + nr, out + no);
  return {nc + r.a, nr + r.b, no + r.c};
}

__attribute__((target("avx2"))) void list_dist_avx2(const std::uint32_t* list, std::uint32_t len,
                                                    const Vec2* pos, Vec2 p, double* dd) {
  const __m256d px = _mm256_set1_pd(p.x), py = _mm256_set1_pd(p.y);
  std::uint32_t t = 0;
  for (; t + 4 <= len; t += 4) {
    __m256d qx, qy;
    load_xy4(pos, list + t, &qx, &qy);
    const __m256d ex = _mm256_sub_pd(qx, px);
    const __m256d ey = _mm256_sub_pd(qy, py);
    _mm256_storeu_pd(dd + t, _mm256_add_pd(_mm256_mul_pd(ex, ex), _mm256_mul_pd(ey, ey)));
  }
  list_dist_scalar(list + t, len - t, pos, p, dd + t);
}

__attribute__((target("avx2"))) FilterCounts split_list_avx2(const std::uint32_t* list,
                                                             const double* dd, std::uint32_t len,
                                                             double contact_sq, double keep_sq,
                                                             std::uint32_t self, std::uint32_t* ct,
                                                             std::uint32_t* cj, double* cd,
                                                             std::uint32_t* out) {
  std::uint32_t nc = 0, nr = 0, no = 0;
  const __m256d csq = _mm256_set1_pd(contact_sq), ksq = _mm256_set1_pd(keep_sq);
  const __m128i vs = _mm_set1_epi32(static_cast<int>(self));
  std::uint32_t t = 0;
  for (; t + 4 <= len; t += 4) {
    const __m128i j = _mm_loadu_si128(reinterpret_cast<const __m128i*>(list + t));
    split4(j, _mm256_loadu_pd(dd + t), csq, ksq, vs, ct, cj, cd, out, &nc, &nr, &no);
  }
  const FilterCounts r = split_list_scalar(list + t, dd + t, len - t, contact_sq, keep_sq, self,
                                           ct + nc, cj + nr, cd + nr, out + no);
  return {nc + r.a, nr + r.b, no + r.c};
}

__attribute__((target("avx2"))) FilterCounts filter_block_avx2(
    const double* bx, const double* by, const std::uint32_t* bid, std::uint32_t n, Vec2 p,
    double contact_sq, double keep_sq, double list_sq, std::uint32_t self, std::uint32_t* ct,
    std::uint32_t* cj, double* cd, std::uint32_t* vl) {
  std::uint32_t nc = 0, nr = 0, nl = 0;
  const __m256d px = _mm256_set1_pd(p.x), py = _mm256_set1_pd(p.y);
  const __m256d csq = _mm256_set1_pd(contact_sq), ksq = _mm256_set1_pd(keep_sq);
  const __m256d lsq = _mm256_set1_pd(list_sq);
  const __m128i vs = _mm_set1_epi32(static_cast<int>(self));
  std::uint32_t t = 0;
  for (; t + 4 <= n; t += 4) {
    const __m128i j = _mm_loadu_si128(reinterpret_cast<const __m128i*>(bid + t));
    const __m256d ex = _mm256_sub_pd(_mm256_loadu_pd(bx + t), px);
    const __m256d ey = _mm256_sub_pd(_mm256_loadu_pd(by + t), py);
    const __m256d d = _mm256_add_pd(_mm256_mul_pd(ex, ex), _mm256_mul_pd(ey, ey));
    const int gt = _mm_movemask_ps(_mm_castsi128_ps(_mm_cmpgt_epi32(j, vs)));
    const int ne = 15 ^ _mm_movemask_ps(_mm_castsi128_ps(_mm_cmpeq_epi32(j, vs)));
    const int mc = _mm256_movemask_pd(_mm256_cmp_pd(d, csq, _CMP_LT_OQ)) & gt;
    const int mi = _mm256_movemask_pd(_mm256_cmp_pd(d, ksq, _CMP_LT_OQ)) & ne;
    const int ml = _mm256_movemask_pd(_mm256_cmp_pd(d, lsq, _CMP_LT_OQ)) & ne & ~mi;
    put_ids(ct + nc, j, mc);
    nc += kT.pop[mc];
    put_ids(cj + nr, j, mi);
    put_d(cd + nr, d, mi);
    nr += kT.pop[mi];
    put_ids(vl + nl, j, ml);
    nl += kT.pop[ml];
  }
  const FilterCounts r = filter_block_scalar(bx + t, by + t, bid + t, n - t, p, contact_sq, keep_sq,
                                             list_sq, self, ct + nc, cj + nr, cd + nr, vl + nl);
  return {nc + r.a, nr + r.b, nl + r.c};
}

__attribute__((target("avx2"))) std::uint64_t neighbor_rel_avx2(
    const int* j, const double* d, int n, const Vec2* pos, const Vec2* vel, Vec2 p, Vec2 v, Vec2 s,
    double* rpx, double* rpy, double* rvx, double* rvy, double* ovx, double* ovy, double* sx,
    double* sy) {
  const __m256d px = _mm256_set1_pd(p.x), py = _mm256_set1_pd(p.y);
  const __m256d vx = _mm256_set1_pd(v.x), vy = _mm256_set1_pd(v.y);
  const __m256d ssx = _mm256_set1_pd(s.x), ssy = _mm256_set1_pd(s.y);
  const __m256d tiny = _mm256_set1_pd(1e-18);
  std::uint64_t coincident = 0;
  for (int k = 0; k < n; k += 4) {
    __m256d qx, qy, wx, wy;
    load_xy4(pos, j + k, &qx, &qy);
    load_xy4(vel, j + k, &wx, &wy);
    _mm256_storeu_pd(rpx + k, _mm256_sub_pd(qx, px));
    _mm256_storeu_pd(rpy + k, _mm256_sub_pd(qy, py));
    _mm256_storeu_pd(rvx + k, _mm256_sub_pd(vx, wx));
    _mm256_storeu_pd(rvy + k, _mm256_sub_pd(vy, wy));
    _mm256_storeu_pd(ovx + k, vx);
    _mm256_storeu_pd(ovy + k, vy);
    _mm256_storeu_pd(sx + k, ssx);
    _mm256_storeu_pd(sy + k, ssy);
    const int m = _mm256_movemask_pd(_mm256_cmp_pd(_mm256_loadu_pd(d + k), tiny, _CMP_LT_OQ));
    coincident |= static_cast<std::uint64_t>(m) << k;
  }
  return n >= 64 ? coincident : coincident & ((std::uint64_t{1} << n) - 1);
}

__attribute__((target("avx2"))) double max_dist_sq_avx2(const int* ids, int n, const Vec2* pos,
                                                        Vec2 p) {
  const __m256d px = _mm256_set1_pd(p.x), py = _mm256_set1_pd(p.y);
  const __m128i lane = _mm_setr_epi32(0, 1, 2, 3);
  __m256d m = _mm256_setzero_pd();
  for (int k = 0; k < n; k += 4) {
    __m256d qx, qy;
    load_xy4(pos, ids + k, &qx, &qy);
    const __m256d ex = _mm256_sub_pd(qx, px);
    const __m256d ey = _mm256_sub_pd(qy, py);
    const __m256d d = _mm256_add_pd(_mm256_mul_pd(ex, ex), _mm256_mul_pd(ey, ey));
    // Lanes past n count as 0 (the max is order-free, so the same bits as the scalar loop).
    const __m128i live = _mm_cmpgt_epi32(_mm_set1_epi32(n - k), lane);
    m = _mm256_max_pd(m, _mm256_and_pd(d, _mm256_castsi256_pd(_mm256_cvtepi32_epi64(live))));
  }
  const __m128d h = _mm_max_pd(_mm256_castpd256_pd128(m), _mm256_extractf128_pd(m, 1));
  return _mm_cvtsd_f64(_mm_max_sd(h, _mm_unpackhi_pd(h, h)));
}

bool use_avx2() {
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx2");
}
}  // namespace

bool filter_kernels_vectorised() {
  static const bool v = use_avx2();
  return v;
}
const FilterKernels& filter_kernels() {
  static const FilterKernels k =
      filter_kernels_vectorised()
          ? FilterKernels{filter_list_avx2, filter_block_avx2, neighbor_rel_avx2,
                          max_dist_sq_avx2, list_dist_avx2,    split_list_avx2}
          : FilterKernels{filter_list_scalar, filter_block_scalar, neighbor_rel_scalar,
                          max_dist_sq_scalar, list_dist_scalar,    split_list_scalar};
  return k;
}
#else
bool filter_kernels_vectorised() {
  return false;
}
const FilterKernels& filter_kernels() {
  static const FilterKernels k{filter_list_scalar, filter_block_scalar, neighbor_rel_scalar,
                               max_dist_sq_scalar, list_dist_scalar,    split_list_scalar};
  return k;
}
#endif

}  // namespace sim::detail
