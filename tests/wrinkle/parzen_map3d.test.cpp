// ParzenMap3D (thesis 5.2.3, eq. 5.5-5.6) against an independent brute-force evaluation of the
// formula written here: both builders over a sweep of grid sizes, angle bins and kernel widths
// with samples inside and outside the texture; the printed error bound; the fallback of the
// fast path to the exact one; mass; sub-pixel kernels; argument validation; thread count.
#include <morphage/wrinkle/parzen_map3d.hpp>

#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <set>
#include <string>
#include <vector>
#if defined(_OPENMP)
#include <omp.h>
#endif

// Everything in a named namespace: the test files of a module are compiled as unity batches.
namespace parzen_map3d_test {

using namespace morphage;

using MapF = ParzenMap3D<float>;
using MapD = ParzenMap3D<double>;
using Sample = MapF::Sample;
const long double kPiL = 3.141592653589793238462643383279502884L;
const double kPiD = 3.14159265358979323846;

// ---- the formula, evaluated directly --------------------------------------------------------

// p at every cell centre (i + 0.5, j + 0.5, (l + 0.5) pi / A), [i][j][l]: a sum over every
// sample and its mirror (W - u, v, pi - phi) of the three 1D factors, the spatial ones over the
// whole grid (no cut), the angle one over every k with |phi_l - phi_s + k pi| <= 14 sp + pi
// (terms beyond are below 1e-42 of the peak), all in long double.
struct Reference {
  std::vector<double> p;
  double max = 0;
};

Reference bruteForce(const std::vector<Sample>& samples, int W, int H, int A, double sigmaS, double sigmaPhi) {
  const long double ss = sigmaS, sp = (long double)sigmaPhi * kPiL / A;
  const long double cs = 1.0L / (ss * std::sqrt(2 * kPiL)), ca = 1.0L / (sp * std::sqrt(2 * kPiL));
  std::vector<long double> acc(static_cast<std::size_t>(W) * H * A, 0.0L), gu(static_cast<std::size_t>(W)),
      gv(static_cast<std::size_t>(H)), ga(static_cast<std::size_t>(A));
  for (const Sample& s : samples)
    for (int mirror = 0; mirror < 2; ++mirror) {
      const long double u = mirror ? W - (long double)s.u : (long double)s.u, v = s.v;
      const long double phi = mirror ? kPiL - (long double)s.phi : (long double)s.phi;
      for (int i = 0; i < W; ++i) gu[std::size_t(i)] = cs * std::exp(-(i + 0.5L - u) * (i + 0.5L - u) / (2 * ss * ss));
      for (int j = 0; j < H; ++j) gv[std::size_t(j)] = cs * std::exp(-(j + 0.5L - v) * (j + 0.5L - v) / (2 * ss * ss));
      const long long k0 = (long long)std::floor((phi - kPiL - 14 * sp) / kPiL) - 1;
      const long long k1 = (long long)std::ceil((phi + 14 * sp) / kPiL) + 1;
      for (int l = 0; l < A; ++l) {
        long double sum = 0;
        for (long long k = k0; k <= k1; ++k) {
          const long double d = (l + 0.5L) * kPiL / A - phi + k * kPiL;
          sum += ca * std::exp(-d * d / (2 * sp * sp));
        }
        ga[std::size_t(l)] = sum;
      }
      for (int i = 0; i < W; ++i)
        for (int j = 0; j < H; ++j) {
          const long double g = gu[std::size_t(i)] * gv[std::size_t(j)];
          long double* c = &acc[(std::size_t(i) * H + std::size_t(j)) * A];
          for (int l = 0; l < A; ++l) c[l] += g * ga[std::size_t(l)];
        }
    }
  Reference r;
  r.p.resize(acc.size());
  const long double scale = 1.0L / (2.0L * samples.size());
  for (std::size_t q = 0; q < acc.size(); ++q) {
    r.p[q] = double(acc[q] * scale);
    r.max = std::max(r.max, r.p[q]);
  }
  return r;
}

// ParzenMap3D<double>::Sample is its own type.
std::vector<MapD::Sample> toD(const std::vector<Sample>& s) {
  std::vector<MapD::Sample> d;
  for (const Sample& x : s) d.push_back({x.u, x.v, x.phi});
  return d;
}

template <class Map>
double worstError(const Map& m, const Reference& ref) {
  REQUIRE(m.data().size() == ref.p.size());
  double w = 0;
  for (std::size_t q = 0; q < ref.p.size(); ++q) w = std::max(w, std::abs(double(m.data()[q]) - ref.p[q]));
  return w;
}

// The bound exactly as `morphage parzen` prints it ("%.1e"), read back.
template <class Map>
double printedBound(double sigmaS, int h, double sigmaPhi) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1e", Map::fastErrorBound(sigmaS, h, sigmaPhi));
  return std::strtod(buf, nullptr);
}

// Samples: a fraction inside [0,W] x [0,H] (some exactly on the border), the rest outside but
// within 3 sigmaS + 4 pixels of it; angles anywhere in [-2 pi, 3 pi].
std::vector<Sample> randomSamples(std::uint32_t seed, int n, int W, int H, double sigmaS, double outsideFraction) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const double m = 3 * sigmaS + 4;
  std::vector<Sample> s;
  for (int k = 0; k < n; ++k) {
    Sample x;
    x.phi = -2 * kPiD + 5 * kPiD * U(rng);
    if (U(rng) < outsideFraction) {
      do {
        x.u = -m + (W + 2 * m) * U(rng);
        x.v = -m + (H + 2 * m) * U(rng);
      } while (x.u >= 0 && x.u <= W && x.v >= 0 && x.v <= H);
    } else {
      x.u = W * U(rng);
      x.v = H * U(rng);
      const int edge = int(U(rng) * 12);
      if (edge == 0) x.u = 0;
      if (edge == 1) x.u = W;
      if (edge == 2) x.v = H;
      if (edge == 3) x.v = 0;
    }
    s.push_back(x);
  }
  return s;
}

struct SweepStats {
  int configs = 0, fastUsed = 0, fallbacks = 0;
  double worstFast = 0, worstFastRatio = 0, worstExact = 0;
  std::string worstWhere;
  std::set<double> fallbackSigmas;
};

// One configuration: exact (double cells) against the formula to 1e-9 of its maximum; the
// default build (float cells) to 1e-4 and to its printed bound; the fast pipeline with double
// cells to its own bound (rounding-free check of the analysis); the fallback rule.
void checkConfig(int W, int H, int A, double sigmaS, double sigmaPhi, std::uint32_t seed, SweepStats& st) {
  const int n = 24 + int(seed % 17);
  const auto samples = randomSamples(seed, n, W, H, sigmaS, 0.3);
  const Reference ref = bruteForce(samples, W, H, A, sigmaS, sigmaPhi);
  INFO("grid " << W << "x" << H << "x" << A << " sigmaS " << sigmaS << " sigmaPhi " << sigmaPhi << " seed " << seed);
  REQUIRE(ref.max > 0);

  const MapD ex = MapD::build(toD(samples), W, H, A, sigmaS, sigmaPhi, MapD::Method::Exact);
  REQUIRE(ex.usedExact());
  REQUIRE(ex.fastSpacing() == 0);
  const double eEx = worstError(ex, ref) / ref.max;
  CAPTURE(eEx);
  REQUIRE(eEx <= 1e-9);

  const MapF fast = MapF::build(samples, W, H, A, sigmaS, sigmaPhi);
  const double eFast = worstError(fast, ref) / ref.max;
  const double bound = printedBound<MapF>(sigmaS, fast.fastSpacing(), sigmaPhi);
  CAPTURE(eFast, bound, fast.fastSpacing(), fast.fastOrder(), fast.usedExact());
  REQUIRE(eFast <= 1e-4);
  REQUIRE(eFast <= bound);
  // fallback exactly when no lattice meets the target (h = 1 is the most accurate)
  const bool shouldFall = !(MapF::fastErrorBound(sigmaS, 1, sigmaPhi) <= MapF::kFastTarget);
  REQUIRE(fast.usedExact() == shouldFall);
  if (sigmaS >= 2.6) REQUIRE_FALSE(fast.usedExact());
  if (fast.usedExact()) {
    REQUIRE(fast.fastSpacing() == 0);
    REQUIRE(fast.method() == MapF::Method::Exact);
  } else {
    REQUIRE(fast.method() == MapF::Method::Fast);
    REQUIRE(fast.fastSpacing() >= 1);
    REQUIRE(bound <= 1e-4);
    const MapD fastD = MapD::build(toD(samples), W, H, A, sigmaS, sigmaPhi);
    REQUIRE(fastD.fastSpacing() == fast.fastSpacing());
    const double eFastD = worstError(fastD, ref) / ref.max;
    CAPTURE(eFastD);
    REQUIRE(eFastD <= MapD::fastErrorBound(sigmaS, fastD.fastSpacing(), sigmaPhi));
  }

  ++st.configs;
  st.worstExact = std::max(st.worstExact, eEx);
  if (fast.usedExact()) {
    ++st.fallbacks;
    st.fallbackSigmas.insert(sigmaS);
  } else {
    ++st.fastUsed;
    if (eFast > st.worstFast) {
      st.worstFast = eFast;
      char b[160];
      std::snprintf(b, sizeof b, "%dx%dx%d sigmaS %g sigmaPhi %g h %d P %d (bound %.1e)", W, H, A, sigmaS, sigmaPhi,
                    fast.fastSpacing(), fast.fastOrder(), bound);
      st.worstWhere = b;
    }
    st.worstFastRatio = std::max(st.worstFastRatio, eFast / bound);
  }
}

void report(const char* name, const SweepStats& st) {
  std::string fs;
  for (double x : st.fallbackSigmas) {
    char b[16];
    std::snprintf(b, sizeof b, " %g", x);
    fs += b;
  }
  std::printf("%s: %d configurations, fast path %d, fallback to exact %d (sigmaS:%s)\n"
              "  worst |fast - formula| / max = %.2e at %s; worst error / printed bound = %.2f\n"
              "  worst |exact - formula| / max = %.2e\n",
              name, st.configs, st.fastUsed, st.fallbacks, fs.c_str(), st.worstFast, st.worstWhere.c_str(),
              st.worstFastRatio, st.worstExact);
}

const int kGrids[4][2] = {{16, 16}, {64, 48}, {64, 64}, {97, 33}};
const int kAngles[8] = {1, 2, 3, 4, 6, 8, 12, 36};
const double kSigmaS[9] = {0.3, 0.7, 1, 2, 2.6, 3, 5, 10, 20};
const double kSigmaPhi[6] = {0.25, 0.5, 1, 2, 3, 6};

// Euler-Maclaurin for the midpoint sum of g_s(x - c) over the cells of [0, n]: the integral minus
// (g'(n - c) - g'(-c)) / 24 (the next term is below 1e-6 for s >= 3).
double cellMass1D(double c, int n, double s) {
  auto Phi = [](double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); };
  auto dg = [&](double z) { return -z / (s * s) * std::exp(-z * z / (2 * s * s)) / (s * std::sqrt(2 * kPiD)); };
  return Phi((n - c) / s) - Phi(-c / s) - (dg(n - c) - dg(-c)) / 24;
}

template <class Map>
double cellSum(const Map& m) {
  double sum = 0;
  for (auto x : m.data()) sum += double(x);
  return sum * kPiD / m.angles();
}

TEST_CASE("ParzenMap3D: both builders equal the brute-force formula over a sweep of sizes and widths",
          "[wrinkle][parzen]") {
  SweepStats st;
  std::uint32_t seed = 1;
  // every (sigmaS, sigmaPhi) pair twice, grid and angle count rotating so that each sigmaS meets
  // all eight angle counts and all four grids
  for (int pass = 0; pass < 2; ++pass)
    for (int a = 0; a < 9; ++a)
      for (int b = 0; b < 6; ++b) {
        const int* g = kGrids[(a + b + 2 * pass) % 4];
        checkConfig(g[0], g[1], kAngles[(3 * a + b + 6 * pass) % 8], kSigmaS[a], kSigmaPhi[b], seed++, st);
      }
  // the cases measured wrong before: 64 x 64 x 12 at sigma 5 / 2 bins, few angle bins with
  // wide angle kernels, sub-pixel kernels, thesis-like widths on a small grid
  for (std::uint32_t s : {101u, 102u, 103u}) checkConfig(64, 64, 12, 5, 2, s, st);
  for (double sp : {2.0, 2.5, 3.0}) checkConfig(64, 64, 8, 5, sp, 110 + std::uint32_t(sp * 2), st);
  for (double sp : {2.0, 3.0}) checkConfig(64, 48, 8, 10, sp, 120 + std::uint32_t(sp), st);
  checkConfig(97, 33, 36, 10, 2, 130, st);
  checkConfig(64, 48, 36, 0.5, 2, 131, st);
  checkConfig(16, 16, 12, 0.3, 2, 132, st);
  report("sweep", st);
}

TEST_CASE("ParzenMap3D: degenerate and extreme sizes", "[wrinkle][parzen]") {
  SweepStats st;
  checkConfig(1, 1, 1, 3, 1, 201, st);      // one cell
  checkConfig(1, 40, 5, 4, 2, 202, st);     // one column
  checkConfig(33, 2, 3, 6, 0.5, 203, st);   // two rows
  checkConfig(24, 20, 360, 3, 0.3, 204, st);  // many narrow angle bins
  checkConfig(16, 16, 4, 200, 1, 205, st);  // kernel far wider than the grid
  checkConfig(40, 30, 2, 64.5, 40, 206, st);  // angle kernel far wider than the period
  checkConfig(64, 48, 6, 2.25, 1, 207, st);   // at the fallback threshold
  checkConfig(64, 48, 6, 2.2, 1, 208, st);
  report("degenerate sizes", st);
}

TEST_CASE("ParzenMap3D: exhaustive sweep (all grids x angle counts x sigmas)", "[wrinkle][parzen][slow]") {
  SweepStats st;
  std::uint32_t seed = 1000;
  for (const auto& g : kGrids)
    for (int A : kAngles)
      for (double ss : kSigmaS)
        for (double sp : kSigmaPhi) checkConfig(g[0], g[1], A, ss, sp, seed++, st);
  report("exhaustive sweep", st);
}

TEST_CASE("ParzenMap3D: the fast path, its bound and its fallback rule", "[wrinkle][parzen]") {
  // thesis settings: fast, a real bound well below 1e-4
  REQUIRE(MapF::fastErrorBound(10, 2, 2) <= 5e-5);
  REQUIRE(MapF::fastErrorBound(10, 0, 2) < 1e-7);  // the exact builder (float cells)
  for (double s : {2.6, 3.0, 5.0, 10.0, 20.0, 100.0, 1000.0}) {
    INFO("sigmaS " << s);
    REQUIRE(MapF::fastErrorBound(s, 1) <= MapF::kFastTarget);
  }
  for (double s : {0.3, 0.7, 1.0, 2.0}) {
    INFO("sigmaS " << s);
    REQUIRE(MapF::fastErrorBound(s, 1) > MapF::kFastTarget);
    const auto m = MapF::build({{5, 5, 1}}, 12, 12, 6, s, 1);
    REQUIRE(m.usedExact());
    REQUIRE(m.fastSpacing() == 0);
  }
  // an empty sample list: all zero, the method still reported
  const auto z = MapF::build({}, 20, 10, 4, 10, 2);
  REQUIRE(z.method() == MapF::Method::Fast);
  REQUIRE(z.maximum() == 0.0f);
  REQUIRE(MapF::build({}, 20, 10, 4, 10, 2, MapF::Method::Exact).usedExact());
  // the bound printed with %.1e is not below the bound itself (rounded up to two digits)
  for (double s : {2.5, 3.3, 7.0, 10.0, 17.0})
    for (int h = 0; h <= 4; ++h) REQUIRE(printedBound<MapF>(s, h, 2) >= MapF::fastErrorBound(s, h, 2));
}

TEST_CASE("ParzenMap3D: samples outside the texture count as the formula says", "[wrinkle][parzen]") {
  // only samples outside [0,W] x [0,H]: their kernel tails reach the grid
  const int W = 40, H = 30, A = 12;
  std::vector<Sample> s = {{-6, 10, 0.3}, {47, 25, 2.0}, {20, -8, 1.0}, {15, 36, -4.0}, {-5, -5, 7.0}};
  for (double ss : {1.0, 3.0, 5.0}) {
    INFO("sigmaS " << ss);
    const Reference ref = bruteForce(s, W, H, A, ss, 1.5);
    REQUIRE(ref.max > 0);
    const MapF f = MapF::build(s, W, H, A, ss, 1.5);
    REQUIRE(worstError(f, ref) <= 1e-4 * ref.max);
    const MapD e = MapD::build(toD(s), W, H, A, ss, 1.5, MapD::Method::Exact);
    REQUIRE(worstError(e, ref) <= 1e-9 * ref.max);
  }
  // far outside: nothing reaches the grid (the formula is below 1e-300 there)
  const MapF far = MapF::build({{-1e6, 5, 1}, {5, 1e300, 1}}, W, H, A, 3, 1.5);
  REQUIRE(far.maximum() == 0.0f);
}

TEST_CASE("ParzenMap3D: mass (cells times cell volume) equals the mass inside", "[wrinkle][parzen]") {
  // far from the border: 1 (sigmaS >= 1, sigmaPhi >= 1 bin: the cell sums equal the integrals)
  for (double ss : {1.0, 3.0, 5.0, 10.0})
    for (int A : {1, 8, 36}) {
      const int W = 150, H = 140;
      const double m = 6 * ss + 2;
      std::mt19937 rng(std::uint32_t(ss * 10 + A));
      std::uniform_real_distribution<double> U(0, 1);
      std::vector<Sample> s;
      for (int k = 0; k < 50; ++k) s.push_back({m + (W - 2 * m) * U(rng), m + (H - 2 * m) * U(rng), 10 * U(rng) - 3});
      INFO("sigmaS " << ss << " A " << A);
      REQUIRE(cellSum(MapF::build(s, W, H, A, ss, 1.0)) == Approx(1.0).margin(1e-4));
      REQUIRE(cellSum(MapF::build(s, W, H, A, ss, 1.0, MapF::Method::Exact)) == Approx(1.0).margin(1e-4));
    }
  // near and across the border: the analytic mass inside (erf, with the Euler-Maclaurin term
  // of the midpoint cells), the same for a sample and its mirror
  const int W = 96, H = 80;
  for (double ss : {3.0, 5.0, 10.0}) {
    const auto s = randomSamples(std::uint32_t(ss), 60, W, H, ss, 0.4);
    double expect = 0;
    for (const Sample& x : s) expect += cellMass1D(x.u, W, ss) * cellMass1D(x.v, H, ss);
    expect /= double(s.size());
    INFO("sigmaS " << ss << " expected mass " << expect);
    REQUIRE(expect < 0.9);
    REQUIRE(cellSum(MapF::build(s, W, H, 12, ss, 1.0)) == Approx(expect).margin(1e-4));
    REQUIRE(cellSum(MapD::build(toD(s), W, H, 12, ss, 1.0, MapD::Method::Exact)) == Approx(expect).margin(1e-4));
  }
}

TEST_CASE("ParzenMap3D: kernels narrower than a pixel", "[wrinkle][parzen]") {
  const int W = 48, H = 40, A = 8;
  for (double ss : {0.3, 0.7}) {
    INFO("sigmaS " << ss);
    // the cells are the formula at the cell centres; their sum is the product of the 1D
    // midpoint sums, e.g. 1.78 for a sample on a cell centre at sigmaS = 0.3 (not a bug)
    const std::vector<Sample> one = {{20.5, 10.5, 0.3}};
    const MapF m1 = MapF::build(one, W, H, A, ss, 1.0);
    REQUIRE(m1.usedExact());
    double s1 = 0;
    for (int i = 0; i < W; ++i) s1 += MapF::gauss(i + 0.5 - 20.5, ss) / 2 + MapF::gauss(i + 0.5 - (W - 20.5), ss) / 2;
    double sv = 0;
    for (int j = 0; j < H; ++j) sv += MapF::gauss(j + 0.5 - 10.5, ss);
    REQUIRE(cellSum(m1) == Approx(s1 * sv).epsilon(1e-5));
    // averaged over many samples at random sub-pixel positions the cell sum is the integral: 1
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> U(0, 1);
    std::vector<Sample> s;
    for (int k = 0; k < 4000; ++k) s.push_back({4 + (W - 8) * U(rng), 4 + (H - 8) * U(rng), 4 * U(rng)});
    const MapF m = MapF::build(s, W, H, A, ss, 1.0);
    REQUIRE(m.usedExact());
    const double mass = cellSum(m);
    INFO("mass " << mass);
    REQUIRE(mass == Approx(1.0).margin(0.03));
    // and cell by cell it is the formula
    const std::vector<Sample> few(s.begin(), s.begin() + 30);
    const Reference ref = bruteForce(few, W, H, A, ss, 1.0);
    REQUIRE(worstError(MapD::build(toD(few), W, H, A, ss, 1.0), ref) <= 1e-9 * ref.max);
  }
}

TEST_CASE("ParzenMap3D: mirror symmetry and period pi of the angle", "[wrinkle][parzen]") {
  const int W = 45, H = 30, A = 12;
  auto s = randomSamples(31, 40, W, H, 4, 0.3);
  for (auto method : {MapF::Method::Fast, MapF::Method::Exact}) {
    const MapF m = MapF::build(s, W, H, A, 4, 1.5, method);
    // the mirror (W - u, v, pi - phi) maps cell (i, j, l) onto (W-1-i, j, A-1-l): equal bits
    for (int i = 0; i < W; ++i)
      for (int j = 0; j < H; ++j)
        for (int l = 0; l < A; ++l) REQUIRE(m(i, j, l) == m(W - 1 - i, j, A - 1 - l));
    // adding k pi to the angles changes nothing (beyond rounding of the reduced angles)
    auto t = s;
    for (std::size_t k = 0; k < t.size(); ++k) t[k].phi += double(int(k % 5) - 2) * kPiD;
    const MapF mt = MapF::build(t, W, H, A, 4, 1.5, method);
    double worst = 0;
    for (std::size_t q = 0; q < m.data().size(); ++q) worst = std::max(worst, double(std::abs(m.data()[q] - mt.data()[q])));
    REQUIRE(worst <= 1e-6 * double(m.maximum()));
  }
  // a single sample near phi = 0 spreads into the last bins
  const MapF one = MapF::build({{20, 15, 0.01}}, W, H, A, 3.0, 1.5, MapF::Method::Exact);
  REQUIRE(double(one(20, 15, A - 1)) > 0.3 * double(one(20, 15, 0)));
}

TEST_CASE("ParzenMap3D: invalid arguments throw InvalidArgument naming them", "[wrinkle][parzen]") {
  const std::vector<Sample> ok = {{5, 5, 1}};
  using Catch::Matchers::Contains;
  REQUIRE_THROWS_WITH(MapF::build(ok, 0, 10, 4, 3, 1), Contains("width") && Contains("got 0"));
  REQUIRE_THROWS_WITH(MapF::build(ok, 10, -2, 4, 3, 1), Contains("height") && Contains("got -2"));
  REQUIRE_THROWS_WITH(MapF::build(ok, 10, 10, 0, 3, 1), Contains("angles") && Contains(">= 1"));
  for (double bad : {0.0, -1.0, double(NAN), double(INFINITY)}) {
    INFO("bad sigma " << bad);
    REQUIRE_THROWS_AS(MapF::build(ok, 10, 10, 4, bad, 1), InvalidArgument);
    REQUIRE_THROWS_WITH(MapF::build(ok, 10, 10, 4, bad, 1), Contains("sigmaS") && Contains("finite and > 0"));
    REQUIRE_THROWS_WITH(MapF::build(ok, 10, 10, 4, 3, bad), Contains("sigmaPhi") && Contains("finite and > 0"));
    REQUIRE_THROWS_AS(MapF(10, 10, 4, bad, 1), InvalidArgument);
    REQUIRE_THROWS_AS(MapF::evaluateExact(ok, 10, 4, 3, bad, 1, 1, 1), InvalidArgument);
    REQUIRE_THROWS_AS(MapF::fastErrorBound(bad, 1), InvalidArgument);
  }
  REQUIRE_THROWS_AS(MapF::fastErrorBound(3, -1), InvalidArgument);
  for (double bad : {double(NAN), double(INFINITY), -double(INFINITY)}) {
    REQUIRE_THROWS_WITH(MapF::build({{1, 1, 1}, {1, 1, 1}, {bad, 1, 1}}, 10, 10, 4, 3, 1), Contains("sample 2"));
    REQUIRE_THROWS_WITH(MapF::build({{1, bad, 1}}, 10, 10, 4, 3, 1, MapF::Method::Exact), Contains("sample 0"));
    REQUIRE_THROWS_AS(MapF::build({{1, 1, bad}}, 10, 10, 4, 3, 1), InvalidArgument);
  }
  REQUIRE_THROWS_AS(MapF(0, 1, 1, 1, 1), InvalidArgument);
  REQUIRE_THROWS_AS(MapF::evaluateExact(ok, 0, 4, 3, 1, 1, 1, 1), InvalidArgument);
}

TEST_CASE("ParzenMap3D: evaluateExact is the formula", "[wrinkle][parzen]") {
  const auto s = randomSamples(77, 30, 40, 30, 3, 0.3);
  for (int A : {1, 3, 12}) {
    const Reference ref = bruteForce(s, 40, 30, A, 3, 2.5);
    for (int q : {0, 17, 500, 3000}) {
      const int l = q % A, j = (q / A) % 30, i = (q / A / 30) % 40;
      const double v = MapF::evaluateExact(s, 40, A, 3, 2.5, i + 0.5, j + 0.5, (l + 0.5) * kPiD / A);
      REQUIRE(v == Approx(ref.p[(std::size_t(i) * 30 + std::size_t(j)) * A + std::size_t(l)]).epsilon(1e-12).margin(1e-300));
    }
  }
}

TEST_CASE("ParzenMap3D: results do not depend on the thread count", "[wrinkle][parzen]") {
  const auto s = randomSamples(5, 400, 120, 90, 6, 0.2);
  auto hash = [](const MapF& m) {
    std::uint64_t h = 1469598103934665603ull;
    for (float x : m.data()) {
      std::uint32_t b;
      std::memcpy(&b, &x, 4);
      h = (h ^ b) * 1099511628211ull;
    }
    return h;
  };
  const MapF f = MapF::build(s, 120, 90, 18, 6, 2), e = MapF::build(s, 120, 90, 18, 2, 2);
  std::printf("checksums (compare across OMP_NUM_THREADS): fast %016llx exact %016llx\n", (unsigned long long)hash(f),
              (unsigned long long)hash(e));
  REQUIRE_FALSE(f.usedExact());
  REQUIRE(e.usedExact());
#if defined(_OPENMP)
  const int before = omp_get_max_threads();
  for (int t : {1, 2, 3}) {
    omp_set_num_threads(t);
    REQUIRE(hash(MapF::build(s, 120, 90, 18, 6, 2)) == hash(f));
    REQUIRE(hash(MapF::build(s, 120, 90, 18, 2, 2)) == hash(e));
  }
  omp_set_num_threads(before);
#endif
}

TEST_CASE("ParzenMap3D: thesis settings (512 x 512 x 36, sigma 10 px, 2 bins) against the formula",
          "[wrinkle][parzen][slow]") {
  // clustered samples like labeled curves: points along random short arcs
  std::mt19937 rng(2026);
  std::uniform_real_distribution<double> U(0, 1);
  std::vector<Sample> s;
  while (s.size() < 100000) {
    double u = 512 * U(rng), v = 512 * U(rng), a = kPiD * U(rng);
    for (int k = 0; k < 50; ++k) {
      s.push_back({u, v, a});
      u += 2 * std::cos(a);
      v += 2 * std::sin(a);
      a += 0.05 * (U(rng) - 0.5);
    }
  }
  const MapF m = MapF::build(s, 512, 512, 36, 10, 2);
  REQUIRE(m.method() == MapF::Method::Fast);
  REQUIRE(m.fastSpacing() >= 2);
  const double bound = printedBound<MapF>(10, m.fastSpacing(), 2);
  // the formula in long double at the cells around the maximum and at random cells
  std::size_t imax = 0;
  for (std::size_t q = 0; q < m.data().size(); ++q)
    if (m.data()[q] > m.data()[imax]) imax = q;
  const long double ss = 10, sp = 2 * kPiL / 36;
  auto formula = [&](int i, int j, int l) {
    long double sum = 0;
    for (const Sample& x : s)
      for (int mir = 0; mir < 2; ++mir) {
        const long double du = i + 0.5L - (mir ? 512 - (long double)x.u : (long double)x.u), dv = j + 0.5L - x.v;
        const long double phi = mir ? kPiL - x.phi : (long double)x.phi;
        long double ga = 0;
        for (int k = -3; k <= 3; ++k) {
          const long double d = (l + 0.5L) * kPiL / 36 - phi + k * kPiL;
          ga += std::exp(-d * d / (2 * sp * sp)) / (sp * std::sqrt(2 * kPiL));
        }
        sum += std::exp(-(du * du + dv * dv) / (2 * ss * ss)) / (2 * kPiL * ss * ss) * ga;
      }
    return double(sum / (2.0L * s.size()));
  };
  double worst = 0, mx = 0;
  std::vector<std::array<int, 3>> cells;
  const int I = int(imax / (512 * 36)), J = int(imax / 36 % 512), L = int(imax % 36);
  for (int d = 0; d < 27; ++d)
    cells.push_back({std::clamp(I + d % 3 - 1, 0, 511), std::clamp(J + d / 3 % 3 - 1, 0, 511), (L + d / 9 + 35) % 36});
  for (int d = 0; d < 150; ++d) cells.push_back({int(rng() % 512), int(rng() % 512), int(rng() % 36)});
  for (const auto& c : cells) {
    const double f = formula(c[0], c[1], c[2]);
    mx = std::max(mx, f);
    worst = std::max(worst, std::abs(double(m(c[0], c[1], c[2])) - f));
  }
  mx = std::max(mx, double(m.maximum()));
  std::printf("thesis settings: h %d P %d printed bound %.1e, sampled error / max %.2e\n", m.fastSpacing(), m.fastOrder(),
              bound, worst / mx);
  REQUIRE(worst <= bound * mx);
  // mass: arcs leave the texture, so the analytic mass inside (the angle factor sums to 1)
  double expect = 0;
  for (const Sample& x : s) expect += cellMass1D(x.u, 512, 10) * cellMass1D(x.v, 512, 10);
  expect /= double(s.size());
  std::printf("  mass %.6f, analytic %.6f\n", cellSum(m), expect);
  REQUIRE(cellSum(m) == Approx(expect).margin(1e-4));
}

}  // namespace parzen_map3d_test
