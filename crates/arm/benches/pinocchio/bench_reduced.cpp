// Pinocchio (C++) anchor for crates/arm's criterion bench on ANY URDF (issue 14): the
// model is reduced to the chain from the root to TOOL with buildReducedModel, the joints
// off the chain locked at 0 or at NAME=VALUE (what crates/arm does), then timed.
//
//   bench_reduced URDF TOOL [NAME=VALUE ...] [--n N_calls] [--r repeats]
//   bench_reduced URDF TOOL [NAME=VALUE ...] --check < "q... v..."   (prints M row-major, nle)
//
// Each repeat runs N calls cycling over 64 random states (q uniform in the limits, or
// [-pi, pi] for continuous joints; v in [-2, 2]); reported: median / min / max ns per call.
// "hybrid_smc_all_terms" is the same work as arm::compute_all_terms: M, nle, g, the tool
// frame pose, its 6xn Jacobian and its classical acceleration at q'' = 0 (the drift).
// Written for this project; built by build.sh beside it against the PyPI wheel `pin`.
#include <pinocchio/parsers/urdf.hpp>
#include <pinocchio/multibody.hpp>
#include <pinocchio/algorithm/model.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/compute-all-terms.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/jacobian.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <iostream>
#include <map>
#include <random>
#include <set>
#include <string>
#include <vector>

namespace pin = pinocchio;
using Clock = std::chrono::steady_clock;
static volatile double g_sink = 0.0;

int main(int argc, char ** argv)
{
  if (argc < 3) { std::fprintf(stderr, "usage: %s URDF TOOL [NAME=VALUE...] [--n N] [--r R] [--check]\n", argv[0]); return 2; }
  const std::string urdf = argv[1], tool = argv[2];
  long N = 200000; int R = 11; bool check = false;
  std::map<std::string, double> locks;
  for (int i = 3; i < argc; ++i)
  {
    std::string a = argv[i];
    if (a == "--n" && i + 1 < argc) N = std::atol(argv[++i]);
    else if (a == "--r" && i + 1 < argc) R = std::atoi(argv[++i]);
    else if (a == "--check") check = true;
    else if (a.find('=') != std::string::npos) locks[a.substr(0, a.find('='))] = std::atof(a.substr(a.find('=') + 1).c_str());
    else { std::fprintf(stderr, "bad argument %s\n", a.c_str()); return 2; }
  }
  pin::Model full;
  pin::urdf::buildModel(urdf, full);
  const pin::FrameIndex fid_full = full.getFrameId(tool);
  if (fid_full >= (pin::FrameIndex)full.nframes) { std::fprintf(stderr, "no frame %s\n", tool.c_str()); return 2; }
  const auto & support = full.supports[full.frames[fid_full].parentJoint];
  std::set<pin::JointIndex> chain(support.begin(), support.end());
  Eigen::VectorXd qref = pin::neutral(full);
  std::vector<pin::JointIndex> lock_ids;
  for (pin::JointIndex j = 1; j < (pin::JointIndex)full.njoints; ++j)
  {
    if (chain.count(j)) continue;
    double x = locks.count(full.names[j]) ? locks[full.names[j]] : 0.0;
    const auto & jm = full.joints[j];
    if (jm.nq() == 2) { qref[jm.idx_q()] = std::cos(x); qref[jm.idx_q() + 1] = std::sin(x); }
    else qref[jm.idx_q()] = x;
    lock_ids.push_back(j);
  }
  pin::Model model = pin::buildReducedModel(full, lock_ids, qref);
  pin::Data data(model);
  const pin::FrameIndex fid = model.getFrameId(tool);
  const int nv = model.nv;
  auto to_q = [&](const Eigen::VectorXd & ang) {
    Eigen::VectorXd q(model.nq);
    for (pin::JointIndex j = 1; j < (pin::JointIndex)model.njoints; ++j)
    {
      const auto & jm = model.joints[j];
      double x = ang[jm.idx_v()];
      if (jm.nq() == 2) { q[jm.idx_q()] = std::cos(x); q[jm.idx_q() + 1] = std::sin(x); }
      else q[jm.idx_q()] = x;
    }
    return q;
  };
  Eigen::Matrix<double, 6, Eigen::Dynamic> J(6, nv);
  Eigen::VectorXd zero = Eigen::VectorXd::Zero(nv);
  double drift_sink = 0.0;
  // The same quantities as arm::compute_all_terms.
  auto hybrid_smc_all_terms = [&](const Eigen::VectorXd & q, const Eigen::VectorXd & v) {
    pin::computeAllTerms(model, data, q, v);  // M (upper), nle, J of all joints, kinematics
    pin::computeGeneralizedGravity(model, data, q);
    pin::forwardKinematics(model, data, q, v, zero);
    pin::updateFramePlacement(model, data, fid);
    pin::getFrameJacobian(model, data, fid, pin::LOCAL_WORLD_ALIGNED, J);
    drift_sink += pin::getFrameClassicalAcceleration(model, data, fid, pin::LOCAL_WORLD_ALIGNED).linear()[2];
  };

  if (check)
  {
    Eigen::VectorXd ang(nv), v(nv);
    std::cout.precision(17);
    for (int i = 0; i < nv; ++i) std::cin >> ang[i];
    for (int i = 0; i < nv; ++i) std::cin >> v[i];
    Eigen::VectorXd q = to_q(ang);
    hybrid_smc_all_terms(q, v);
    Eigen::MatrixXd M = data.M;
    M.triangularView<Eigen::StrictlyLower>() = M.transpose().triangularView<Eigen::StrictlyLower>();
    for (int i = 0; i < nv; ++i) for (int j = 0; j < nv; ++j) std::cout << M(i, j) << ' ';
    for (int i = 0; i < nv; ++i) std::cout << data.nle[i] << (i + 1 == nv ? '\n' : ' ');
    return 0;
  }

  constexpr int K = 64;
  std::mt19937_64 rng(12345);
  std::uniform_real_distribution<double> u1(-1.0, 1.0);
  std::vector<Eigen::VectorXd> qs(K), vs(K), as(K);
  for (int k = 0; k < K; ++k)
  {
    Eigen::VectorXd ang(nv);
    vs[k].resize(nv); as[k].resize(nv);
    for (pin::JointIndex j = 1; j < (pin::JointIndex)model.njoints; ++j)
    {
      const auto & jm = model.joints[j];
      double lo = -M_PI, hi = M_PI;
      if (jm.nq() == 1) { lo = model.lowerPositionLimit[jm.idx_q()]; hi = model.upperPositionLimit[jm.idx_q()]; }
      ang[jm.idx_v()] = std::uniform_real_distribution<double>(lo, hi)(rng);
    }
    qs[k] = to_q(ang);
    for (int i = 0; i < nv; ++i) { vs[k][i] = 2.0 * u1(rng); as[k][i] = 5.0 * u1(rng); }
  }
  struct Case { const char * name; std::function<double(int)> fn; };
  std::vector<Case> cases = {
    {"rnea", [&](int k) { return pin::rnea(model, data, qs[k], vs[k], as[k])[0]; }},
    {"crba", [&](int k) { return pin::crba(model, data, qs[k])(0, 1); }},
    {"computeAllTerms", [&](int k) { pin::computeAllTerms(model, data, qs[k], vs[k]); return data.nle[0]; }},
    {"hybrid_smc_all_terms", [&](int k) { hybrid_smc_all_terms(qs[k], vs[k]); return data.nle[0] + J(0, 0); }},
  };
  std::printf("Pinocchio %s, Eigen %d.%d.%d, %s -> tool %s: reduced nv=%d (full nv=%d, %zu joints locked), N=%ld x %d repeats\n",
              PINOCCHIO_VERSION, EIGEN_WORLD_VERSION, EIGEN_MAJOR_VERSION, EIGEN_MINOR_VERSION, urdf.c_str(), tool.c_str(),
              nv, full.nv, lock_ids.size(), N, R);
  for (auto & c : cases)
  {
    double s = 0;
    for (long i = 0; i < N / 10; ++i) s += c.fn(int(i & (K - 1)));
    std::vector<double> ns;
    for (int r = 0; r < R; ++r)
    {
      auto t0 = Clock::now();
      for (long i = 0; i < N; ++i) s += c.fn(int(i & (K - 1)));
      auto t1 = Clock::now();
      ns.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count() / double(N));
    }
    g_sink = g_sink + s + drift_sink;
    std::sort(ns.begin(), ns.end());
    std::printf("%-28s median %8.1f ns/call   min %8.1f   max %8.1f\n", c.name, ns[ns.size() / 2], ns.front(), ns.back());
  }
  return 0;
}
