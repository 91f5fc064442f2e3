// test_gmm.cpp - Gaussian mixtures: recovery of planted mixtures (2-D fast path and general
// dimension), weights, model selection, determinism, degenerate and bad input.
#include <Eigen/Cholesky>
#include <catch2/catch.hpp>
#include <cmath>
#include <random>

#include "sim/gmm.h"

namespace {

struct Planted {
  std::vector<Eigen::VectorXd> means;
  std::vector<Eigen::MatrixXd> covs;
  std::vector<double> weights;
};

/// Draws `n` samples from a planted mixture (deterministic for `seed`).
Eigen::MatrixXd sample(const Planted& p, int n, unsigned seed, std::vector<int>* labels = nullptr) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> nd(0, 1);
  std::discrete_distribution<int> pick(p.weights.begin(), p.weights.end());
  const int d = static_cast<int>(p.means[0].size());
  Eigen::MatrixXd X(n, d);
  for (int i = 0; i < n; ++i) {
    int j = pick(rng);
    if (labels) labels->push_back(j);
    Eigen::MatrixXd L = p.covs[j].llt().matrixL();
    Eigen::VectorXd z(d);
    for (int c = 0; c < d; ++c) z(c) = nd(rng);
    X.row(i) = (p.means[j] + L * z).transpose();
  }
  return X;
}

Planted planted_2d() {
  Planted p;
  Eigen::Vector2d m0(0, 0), m1(10, 0), m2(4, 9);
  Eigen::Matrix2d c0, c1, c2;
  c0 << 1.0, 0.3, 0.3, 0.5;
  c1 << 0.6, -0.2, -0.2, 1.5;
  c2 << 2.0, 0.0, 0.0, 0.3;
  p.means = {m0, m1, m2};
  p.covs = {c0, c1, c2};
  p.weights = {0.5, 0.3, 0.2};
  return p;
}

Planted planted_nd(int d) {
  Planted p;
  for (int j = 0; j < 3; ++j) {
    Eigen::VectorXd m = Eigen::VectorXd::Zero(d);
    m(j % d) = 8.0 * (j + 1);
    Eigen::MatrixXd c = Eigen::MatrixXd::Identity(d, d) * (0.5 + 0.25 * j);
    c(0, 1) = c(1, 0) = 0.1;
    p.means.push_back(m);
    p.covs.push_back(c);
  }
  p.weights = {0.4, 0.35, 0.25};
  return p;
}

/// Index of the fitted component closest to `m`.
int nearest(const sim::Gmm& g, const Eigen::VectorXd& m) {
  int best = 0;
  for (int j = 1; j < g.k(); ++j)
    if ((g.means[j] - m).norm() < (g.means[best] - m).norm()) best = j;
  return best;
}

void require_valid(const sim::Gmm& g) {
  double ws = 0;
  for (int j = 0; j < g.k(); ++j) {
    REQUIRE(std::isfinite(g.weights[j]));
    REQUIRE(g.weights[j] > 0);
    ws += g.weights[j];
    REQUIRE(g.means[j].allFinite());
    REQUIRE(g.covs[j].allFinite());
    Eigen::LLT<Eigen::MatrixXd> llt(g.covs[j]);
    REQUIRE(llt.info() == Eigen::Success);
  }
  REQUIRE(ws == Approx(1.0).margin(1e-9));
  REQUIRE(std::isfinite(g.mean_log_likelihood));
  REQUIRE(std::isfinite(g.bic()));
  REQUIRE(std::isfinite(g.aic()));
}

// A 3-component fit of `X` with `gp` otherwise.
sim::Gmm fit3(const Eigen::MatrixXd& X, sim::GmmParams gp = sim::GmmParams()) {
  gp.k = 3;
  sim::Gmm g;
  REQUIRE(sim::fit_gmm(X, {}, gp, &g));
  return g;
}

// `g` has each planted component of `p`: the nearest fitted mean within `mean_tol`, its
// covariance within `cov_tol` (Frobenius norm), its weight within 0.03.
void check_recovers(const sim::Gmm& g, const Planted& p, double mean_tol, double cov_tol) {
  for (int j = 0; j < 3; ++j) {
    int f = nearest(g, p.means[j]);
    CHECK((g.means[f] - p.means[j]).norm() < mean_tol);
    CHECK((g.covs[f] - p.covs[j]).norm() < cov_tol);
    CHECK(g.weights[f] == Approx(p.weights[j]).margin(0.03));
  }
}

}  // namespace

TEST_CASE("GMM fitting recovers planted mixtures", "[gmm]") {
  SECTION("Should recover a planted 2-D mixture (means, covariances, weights)") {
    Planted p = planted_2d();
    Eigen::MatrixXd X = sample(p, 6000, 7);
    sim::GmmParams gp;
    gp.restarts = 3;
    const sim::Gmm g = fit3(X, gp);
    REQUIRE(g.k() == 3);
    REQUIRE(g.dim == 2);
    require_valid(g);
    check_recovers(g, p, 0.1, 0.15);
  }
  SECTION("Should recover a planted 5-D mixture (general dimension path)") {
    Planted p = planted_nd(5);
    Eigen::MatrixXd X = sample(p, 3000, 11);
    sim::GmmParams gp;
    gp.restarts = 2;
    const sim::Gmm g = fit3(X, gp);
    REQUIRE(g.dim == 5);
    require_valid(g);
    check_recovers(g, p, 0.15, 0.25);
  }
  SECTION("Should report a mean log-likelihood equal to the mean of score_samples") {
    Planted p = planted_2d();
    Eigen::MatrixXd X = sample(p, 2000, 3);
    const sim::Gmm g = fit3(X);
    CHECK(g.score_samples(X).mean() == Approx(g.mean_log_likelihood).epsilon(1e-10));
    Eigen::MatrixXd r = g.predict_proba(X);
    CHECK((r.rowwise().sum().array() - 1.0).abs().maxCoeff() < 1e-12);
    std::vector<int> lab = g.predict(X);
    REQUIRE(lab.size() == 2000);
    for (int l : lab) REQUIRE((l >= 0 && l < 3));
  }
  SECTION("Should count parameters and compute BIC/AIC from the total log-likelihood") {
    Planted p = planted_2d();
    Eigen::MatrixXd X = sample(p, 500, 5);
    const sim::Gmm g = fit3(X);
    CHECK(g.num_parameters() == 2 + 6 + 9);
    const double ll = g.mean_log_likelihood * 500;
    CHECK(g.bic() == Approx(-2 * ll + 17 * std::log(500.0)));
    CHECK(g.aic() == Approx(-2 * ll + 34));
  }
}

TEST_CASE("GMM sample weights", "[gmm]") {
  SECTION("Should give the same model for integer weights as for duplicated samples") {
    Planted p = planted_2d();
    Eigen::MatrixXd X = sample(p, 400, 21);
    std::vector<double> w(400);
    std::vector<int> rows;
    for (int i = 0; i < 400; ++i) {
      w[i] = 1 + i % 3;
      for (int r = 0; r < w[i]; ++r) rows.push_back(i);
    }
    Eigen::MatrixXd Xd(rows.size(), 2);
    for (size_t r = 0; r < rows.size(); ++r) Xd.row(r) = X.row(rows[r]);
    sim::GmmParams gp;
    gp.k = 3;
    gp.tol = 1e-12;
    gp.max_iter = 2000;
    sim::Gmm gw, gd;
    REQUIRE(sim::fit_gmm(X, w, gp, &gw));
    REQUIRE(sim::fit_gmm(Xd, {}, gp, &gd));
    CHECK(gw.total_weight == Approx(static_cast<double>(rows.size())));
    CHECK(gw.mean_log_likelihood == Approx(gd.mean_log_likelihood).epsilon(1e-8));
    CHECK(gw.bic() == Approx(gd.bic()).epsilon(1e-8));
    for (int j = 0; j < 3; ++j) {
      int f = nearest(gd, gw.means[j]);
      CHECK((gw.means[j] - gd.means[f]).norm() < 1e-6);
      CHECK((gw.covs[j] - gd.covs[f]).norm() < 1e-6);
      CHECK(gw.weights[j] == Approx(gd.weights[f]).margin(1e-8));
    }
  }
  SECTION("Should ignore samples of weight 0") {
    Planted p = planted_2d();
    Eigen::MatrixXd X = sample(p, 300, 2);
    Eigen::MatrixXd Xo(301, 2);
    Xo.topRows(300) = X;
    Xo.row(300) << 1e3, -1e3;  // a far outlier with weight 0
    std::vector<double> w(301, 1.0);
    w[300] = 0;
    sim::GmmParams gp;
    gp.k = 3;
    gp.tol = 1e-10;
    gp.max_iter = 1000;
    sim::Gmm a, b;
    REQUIRE(sim::fit_gmm(X, {}, gp, &a));
    REQUIRE(sim::fit_gmm(Xo, w, gp, &b));
    CHECK(b.mean_log_likelihood == Approx(a.mean_log_likelihood).epsilon(1e-8));
  }
}

TEST_CASE("GMM model selection", "[gmm]") {
  SECTION("Should pick the planted k by BIC in 2-D") {
    Eigen::MatrixXd X = sample(planted_2d(), 1500, 9);
    sim::GmmParams gp;
    gp.restarts = 2;
    sim::GmmSelection sel;
    REQUIRE(sim::select_gmm(X, {}, 1, 6, gp, sim::Criterion::BIC, &sel));
    CHECK(sel.best.k() == 3);
    REQUIRE(sel.ks == std::vector<int>{1, 2, 3, 4, 5, 6});
    REQUIRE(sel.scores.size() == 6);
    CHECK(sel.scores[2] == Approx(sel.best.bic()));
  }
  SECTION("Should pick the planted k by BIC in 4-D and by AIC in 2-D") {
    Eigen::MatrixXd X = sample(planted_nd(4), 1200, 4);
    sim::GmmParams gp;
    gp.restarts = 2;
    sim::GmmSelection sel;
    REQUIRE(sim::select_gmm(X, {}, 1, 5, gp, sim::Criterion::BIC, &sel));
    CHECK(sel.best.k() == 3);
    Eigen::MatrixXd X2 = sample(planted_2d(), 1500, 19);
    REQUIRE(sim::select_gmm(X2, {}, 1, 5, gp, sim::Criterion::AIC, &sel));
    CHECK(sel.best.k() >= 3);
  }
  SECTION("Should clamp the k range to the number of samples") {
    Eigen::MatrixXd X(3, 2);
    X << 0, 0, 5, 5, 10, 0;
    sim::GmmSelection sel;
    REQUIRE(sim::select_gmm(X, {}, 1, 6, sim::GmmParams(), sim::Criterion::BIC, &sel));
    CHECK(sel.ks.back() == 3);
    require_valid(sel.best);
  }
}

TEST_CASE("GMM sweep by splitting (select_gmm_split)", "[gmm]") {
  SECTION("Should split the widest component along its long axis") {
    // One component fitted to two 4-D clusters 8 apart along x: the split puts one new mean on
    // each side, along x, with half the weight each, PD covariances.
    Planted two;
    for (double x : {-4.0, 4.0}) {
      Eigen::VectorXd m = Eigen::VectorXd::Zero(4);
      m(0) = x;
      two.means.push_back(m);
      two.covs.push_back(Eigen::MatrixXd::Identity(4, 4) * 0.3);
    }
    two.weights = {0.5, 0.5};
    const Eigen::MatrixXd X = sample(two, 600, 5);
    sim::GmmParams gp;
    gp.k = 1;
    sim::Gmm one;
    REQUIRE(sim::fit_gmm(X, {}, gp, &one));
    const sim::Gmm s = sim::split_widest_component(one, 0.6);
    REQUIRE(s.k() == 2);
    require_valid(s);
    CHECK(s.weights[0] == Approx(0.5));
    const Eigen::VectorXd d = s.means[1] - s.means[0];
    CHECK(std::abs(d(0)) > 0.9 * d.norm());  // along x
    CHECK(d.norm() == Approx(2 * 0.6 * std::sqrt(one.covs[0](0, 0))).epsilon(0.05));
  }
  SECTION("Should find the planted k in 4-D and stop `patience` k after the lowest BIC") {
    const Eigen::MatrixXd X = sample(planted_nd(4), 1200, 4);
    sim::GmmParams gp;
    sim::GmmSelection sel;
    REQUIRE(sim::select_gmm_split(X, {}, 12, gp, sim::Criterion::BIC, 2, &sel));
    CHECK(sel.best.k() == 3);
    require_valid(sel.best);
    REQUIRE(sel.ks == std::vector<int>{1, 2, 3, 4, 5});
    CHECK(sel.scores[2] == Approx(sel.best.bic()));
    // The same model as a full sweep finds (its BIC within 1 %).
    sim::GmmSelection full;
    gp.restarts = 2;
    REQUIRE(sim::select_gmm(X, {}, 1, 5, gp, sim::Criterion::BIC, &full));
    CHECK(sel.best.bic() == Approx(full.best.bic()).epsilon(0.01));
  }
  SECTION("Should clamp k to the sample count and reject bad settings") {
    Eigen::MatrixXd X(3, 2);
    X << 0, 0, 5, 5, 10, 0;
    sim::GmmSelection sel;
    REQUIRE(sim::select_gmm_split(X, {}, 6, sim::GmmParams(), sim::Criterion::BIC, 3, &sel));
    CHECK(sel.ks.back() <= 3);
    require_valid(sel.best);
    CHECK_THAT(
        sim::select_gmm_split(X, {}, 0, sim::GmmParams(), sim::Criterion::BIC, 3, &sel).message(),
        Catch::Contains("k_max"));
    CHECK_THAT(
        sim::select_gmm_split(X, {}, 4, sim::GmmParams(), sim::Criterion::BIC, 0, &sel).message(),
        Catch::Contains("patience"));
    Eigen::MatrixXd bad = X;
    bad(1, 1) = std::nan("");
    CHECK_THAT(
        sim::select_gmm_split(bad, {}, 4, sim::GmmParams(), sim::Criterion::BIC, 3, &sel).message(),
        Catch::Contains("sample 1"));
  }
}

TEST_CASE("GMM determinism", "[gmm]") {
  SECTION("Should give bit-identical models for the same seed") {
    Eigen::MatrixXd X = sample(planted_2d(), 1000, 1);
    sim::GmmParams gp;
    gp.k = 4;
    gp.restarts = 3;
    gp.seed = 42;
    sim::Gmm a, b;
    REQUIRE(sim::fit_gmm(X, {}, gp, &a));
    REQUIRE(sim::fit_gmm(X, {}, gp, &b));
    CHECK(a.mean_log_likelihood == b.mean_log_likelihood);
    CHECK(a.iterations == b.iterations);
    for (int j = 0; j < 4; ++j) {
      CHECK(a.means[j] == b.means[j]);
      CHECK(a.covs[j] == b.covs[j]);
      CHECK(a.weights[j] == b.weights[j]);
    }
  }
  SECTION("Should start EM from gmm_initial_model (k-means++ + Lloyd)") {
    Eigen::MatrixXd X = sample(planted_2d(), 1000, 1);
    sim::GmmParams gp;
    gp.k = 3;
    sim::Gmm init, fit;
    REQUIRE(sim::gmm_initial_model(X, {}, gp, 0, &init));
    REQUIRE(init.k() == 3);
    for (int j = 0; j < 3; ++j) REQUIRE(init.means[j].allFinite());
    gp.max_iter = 1;
    REQUIRE(sim::fit_gmm(X, {}, gp, &fit));
    // One EM iteration from the initial model: the weights move but stay close.
    double moved = 0;
    for (int j = 0; j < 3; ++j) moved += std::abs(fit.weights[j] - init.weights[j]);
    CHECK(moved < 0.2);
    CHECK(fit.iterations == 1);
  }
}

TEST_CASE("GMM degenerate data gives valid models", "[gmm]") {
  sim::GmmParams gp;
  gp.restarts = 2;
  SECTION("Should fit one point") {
    Eigen::MatrixXd X(1, 2);
    X << 3, 4;
    gp.k = 3;
    sim::Gmm g;
    REQUIRE(sim::fit_gmm(X, {}, gp, &g));
    CHECK(g.k() == 1);
    require_valid(g);
    CHECK(g.means[0].isApprox(Eigen::Vector2d(3, 4)));
  }
  SECTION("Should fit all-identical points with more components than distinct points") {
    Eigen::MatrixXd X = Eigen::MatrixXd::Constant(50, 2, 7.0);
    gp.k = 4;
    sim::Gmm g;
    REQUIRE(sim::fit_gmm(X, {}, gp, &g));
    require_valid(g);
  }
  SECTION("Should fit collinear points (2-D and 3-D), also with reg_covar = 0") {
    for (double reg : {1e-6, 0.0}) {
      for (int d : {2, 3}) {
        Eigen::MatrixXd X(40, d);
        for (int i = 0; i < 40; ++i) {
          for (int c = 0; c < d; ++c) X(i, c) = (c + 1) * (i % 20) * 0.5 + (i < 20 ? 0 : 100);
        }
        gp.k = 2;
        gp.reg_covar = reg;
        sim::Gmm g;
        REQUIRE(sim::fit_gmm(X, {}, gp, &g));
        require_valid(g);
        CHECK(g.score_samples(X).allFinite());
      }
    }
  }
  SECTION("Should fit k larger than the number of distinct points") {
    Eigen::MatrixXd X(30, 2);
    for (int i = 0; i < 30; ++i) X.row(i) << (i % 3) * 5.0, (i % 3) * -2.0;
    gp.k = 6;
    sim::Gmm g;
    REQUIRE(sim::fit_gmm(X, {}, gp, &g));
    CHECK(g.k() == 6);
    require_valid(g);
    sim::GmmSelection sel;
    REQUIRE(sim::select_gmm(X, {}, 1, 8, gp, sim::Criterion::BIC, &sel));
    require_valid(sel.best);
    CHECK(sel.best.k() >= 3);
  }
  SECTION("Should fit far-apart clusters where densities underflow (log-domain fallback)") {
    Eigen::MatrixXd X(200, 2);
    for (int i = 0; i < 200; ++i)
      X.row(i) << (i < 100 ? 0.0 : 1e5) + 0.01 * (i % 10), 0.01 * (i % 7);
    gp.k = 1;
    sim::Gmm g;
    REQUIRE(sim::fit_gmm(X, {}, gp, &g));
    require_valid(g);
    gp.k = 2;
    REQUIRE(sim::fit_gmm(X, {}, gp, &g));
    require_valid(g);
  }
}

TEST_CASE("GMM rejects bad input with a message", "[gmm]") {
  Eigen::MatrixXd X = sample(planted_2d(), 50, 1);
  sim::GmmParams gp;
  gp.k = 2;
  sim::Gmm g;
  SECTION("Should reject NaN and infinity, naming the sample") {
    X(7, 1) = std::nan("");
    sim::Status s = sim::fit_gmm(X, {}, gp, &g);
    REQUIRE_FALSE(s);
    CHECK_THAT(s.message(), Catch::Contains("sample 7"));
    X(7, 1) = INFINITY;
    CHECK_FALSE(sim::fit_gmm(X, {}, gp, &g));
  }
  SECTION("Should reject empty data") {
    sim::Status s = sim::fit_gmm(Eigen::MatrixXd(0, 2), {}, gp, &g);
    REQUIRE_FALSE(s);
    CHECK_THAT(s.message(), Catch::Contains("no data"));
  }
  SECTION("Should reject negative, NaN, mis-sized or all-zero weights") {
    std::vector<double> w(50, 1.0);
    w[3] = -1;
    sim::Status s = sim::fit_gmm(X, w, gp, &g);
    REQUIRE_FALSE(s);
    CHECK_THAT(s.message(), Catch::Contains("weight 3"));
    w[3] = std::nan("");
    CHECK_FALSE(sim::fit_gmm(X, w, gp, &g));
    CHECK_FALSE(sim::fit_gmm(X, std::vector<double>(49, 1.0), gp, &g));
    CHECK_FALSE(sim::fit_gmm(X, std::vector<double>(50, 0.0), gp, &g));
  }
  SECTION("Should reject bad parameters") {
    gp.k = 0;
    sim::Status s = sim::fit_gmm(X, {}, gp, &g);
    REQUIRE_FALSE(s);
    CHECK_THAT(s.message(), Catch::Contains("k = 0"));
    gp.k = 2;
    gp.reg_covar = -1;
    CHECK_FALSE(sim::fit_gmm(X, {}, gp, &g));
    gp.reg_covar = 1e-6;
    gp.max_iter = 0;
    CHECK_FALSE(sim::fit_gmm(X, {}, gp, &g));
    gp.max_iter = 100;
    gp.tol = std::nan("");
    CHECK_FALSE(sim::fit_gmm(X, {}, gp, &g));
    gp.tol = 1e-3;
    gp.restarts = 0;
    CHECK_FALSE(sim::fit_gmm(X, {}, gp, &g));
    gp.restarts = 1;
    sim::GmmSelection sel;
    CHECK_FALSE(sim::select_gmm(X, {}, 3, 2, gp, sim::Criterion::BIC, &sel));
    CHECK_FALSE(sim::select_gmm(X, {}, 0, 2, gp, sim::Criterion::BIC, &sel));
  }
}
