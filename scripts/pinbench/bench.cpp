// Native C++ timings of Pinocchio's RNEA, CRBA and ABA (its forward
// dynamics) on the models dump_models.py wrote, for comparison with
// forcectl's criterion benchmarks `dynamics/{rnea,crba,fd}_{panda,ur5}`.
//
// Header-only: the algorithms are compiled here (-O3 -march=native, Eigen's
// own alignment), nothing of the wheel's precompiled libraries is linked.
// The model is rebuilt joint by joint from the dump (Pinocchio's own URDF
// parse, done in Python), so no URDF parser is needed here.
//
//   bench [--batches B] [--iters I] FILE.model ...
//
// prints per robot and algorithm one line
//   RESULT robot=NAME algo=ALGO median_ns=.. min_ns=..
// (median and fastest of B batches of I calls each, ns per call), after
// checking the results against Pinocchio's from Python (relative error).

#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/multibody.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <map>
#include <string>
#include <vector>

namespace pin = pinocchio;
using Eigen::MatrixXd;
using Eigen::VectorXd;

struct Dump
{
  pin::Model model;
  VectorXd q, v, a, tau, ddq;
  MatrixXd m;
};

static void fail(const std::string & file, const std::string & what)
{
  std::cerr << file << ": " << what << "\n";
  std::exit(2);
}

static VectorXd read_row(std::istream & in, const std::string & file, const char * key, long n)
{
  std::string k;
  in >> k;
  if (k != key)
    fail(file, std::string("expected line `") + key + "`, found `" + k + "`");
  VectorXd x(n);
  for (long i = 0; i < n; ++i)
    if (!(in >> x[i]))
      fail(file, std::string("short line `") + key + "`");
  return x;
}

template<class JM>
static pin::JointIndex add(pin::Model & m, pin::JointIndex parent, const JM & jm, const pin::SE3 & x, int i)
{
  return m.addJoint(parent, jm, x, "joint" + std::to_string(i));
}

static Dump load(const std::string & file)
{
  std::ifstream in(file);
  if (!in)
    fail(file, "cannot open");
  long nq, nv, nj;
  if (!(in >> nq >> nv >> nj))
    fail(file, "bad header");
  Dump d;
  for (int i = 1; i <= nj; ++i)
  {
    std::string type;
    unsigned long parent;
    double r[9], p[3], s[3], mass, c[3], ic[6];
    in >> type >> parent;
    for (double & x : r)
      in >> x;
    for (double & x : p)
      in >> x;
    for (double & x : s)
      in >> x;
    in >> mass >> c[0] >> c[1] >> c[2];
    for (double & x : ic)
      in >> x;
    if (!in)
      fail(file, "bad joint line " + std::to_string(i));
    Eigen::Matrix3d rot;
    rot << r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8];
    const pin::SE3 x(rot, Eigen::Vector3d(p[0], p[1], p[2]));
    const Eigen::Vector3d axis(s[0], s[1], s[2]);
    pin::Model & m = d.model;
    pin::JointIndex id;
    if (type == "RX")
      id = add(m, parent, pin::JointModelRX(), x, i);
    else if (type == "RY")
      id = add(m, parent, pin::JointModelRY(), x, i);
    else if (type == "RZ")
      id = add(m, parent, pin::JointModelRZ(), x, i);
    else if (type == "RUBX")
      id = add(m, parent, pin::JointModelRUBX(), x, i);
    else if (type == "RUBY")
      id = add(m, parent, pin::JointModelRUBY(), x, i);
    else if (type == "RUBZ")
      id = add(m, parent, pin::JointModelRUBZ(), x, i);
    else if (type == "RevoluteUnaligned")
      id = add(m, parent, pin::JointModelRevoluteUnaligned(axis), x, i);
    else if (type == "PX")
      id = add(m, parent, pin::JointModelPX(), x, i);
    else if (type == "PY")
      id = add(m, parent, pin::JointModelPY(), x, i);
    else if (type == "PZ")
      id = add(m, parent, pin::JointModelPZ(), x, i);
    else if (type == "PrismaticUnaligned")
      id = add(m, parent, pin::JointModelPrismaticUnaligned(axis), x, i);
    else
      fail(file, "joint " + std::to_string(i) + ": unsupported type " + type);
    Eigen::Matrix3d inertia;
    inertia << ic[0], ic[1], ic[3], ic[1], ic[2], ic[4], ic[3], ic[4], ic[5];
    m.appendBodyToJoint(id, pin::Inertia(mass, Eigen::Vector3d(c[0], c[1], c[2]), inertia), pin::SE3::Identity());
  }
  if (d.model.nq != nq || d.model.nv != nv)
    fail(file, "rebuilt model has other nq/nv than the dump");
  d.q = read_row(in, file, "q", nq);
  d.v = read_row(in, file, "v", nv);
  d.a = read_row(in, file, "a", nv);
  d.tau = read_row(in, file, "tau", nv);
  d.ddq = read_row(in, file, "ddq", nv);
  VectorXd m = read_row(in, file, "M", nv * nv);
  d.m = Eigen::Map<MatrixXd>(m.data(), nv, nv).transpose();
  return d;
}

// keeps the compiler from dropping the timed call
static inline void keep(const void * p)
{
  asm volatile("" : : "g"(p) : "memory");
}

template<class F>
static void time(const std::string & robot, const char * algo, int batches, int iters, F && f)
{
  for (int i = 0; i < iters; ++i)
    f();
  std::vector<double> ns(batches);
  for (double & t : ns)
  {
    const auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < iters; ++i)
      f();
    const auto t1 = std::chrono::steady_clock::now();
    t = std::chrono::duration<double, std::nano>(t1 - t0).count() / iters;
  }
  std::sort(ns.begin(), ns.end());
  std::printf(
    "RESULT robot=%s algo=%s median_ns=%.1f min_ns=%.1f\n", robot.c_str(), algo, ns[ns.size() / 2],
    ns.front());
  std::fflush(stdout);
}

static double rel(const MatrixXd & x, const MatrixXd & ref)
{
  return (x - ref).cwiseAbs().maxCoeff() / std::max(ref.cwiseAbs().maxCoeff(), 1e-300);
}

int main(int argc, char ** argv)
{
  int batches = 50, iters = 20000;
  std::vector<std::string> files;
  for (int i = 1; i < argc; ++i)
  {
    const std::string arg = argv[i];
    if (arg == "--batches" && i + 1 < argc)
      batches = std::atoi(argv[++i]);
    else if (arg == "--iters" && i + 1 < argc)
      iters = std::atoi(argv[++i]);
    else
      files.push_back(arg);
  }
  if (files.empty() || batches < 1 || iters < 1)
  {
    std::cerr << "usage: bench [--batches B] [--iters I] FILE.model ...\n";
    return 2;
  }
  for (const std::string & file : files)
  {
    std::string robot = file.substr(file.find_last_of('/') + 1);
    robot = robot.substr(0, robot.find('.'));
    const Dump d = load(file);
    const pin::Model & model = d.model;
    pin::Data data(model);

    // the results first, against Pinocchio's own from Python
    const double e_tau = rel(pin::rnea(model, data, d.q, d.v, d.a), d.tau);
    const double e_ddq = rel(pin::aba(model, data, d.q, d.v, d.tau), d.ddq);
    data.M.setZero();
    pin::crba(model, data, d.q);
    data.M.triangularView<Eigen::StrictlyLower>() = data.M.transpose();
    const double e_m = rel(data.M, d.m);
    std::printf(
      "# %s: %d joints, rel. error against python: rnea %.1e, crba %.1e, aba %.1e\n", robot.c_str(),
      model.njoints - 1, e_tau, e_m, e_ddq);
    if (!(e_tau < 1e-12 && e_m < 1e-12 && e_ddq < 1e-10))
      fail(file, "results differ from Pinocchio's in Python");

    time(robot, "rnea", batches, iters, [&] {
      pin::rnea(model, data, d.q, d.v, d.a);
      keep(data.tau.data());
    });
    // Pinocchio's CRBA fills the upper triangle only
    time(robot, "crba", batches, iters, [&] {
      pin::crba(model, data, d.q);
      keep(data.M.data());
    });
    // ... and with the lower one copied, the full matrix forcectl returns
    time(robot, "crba_full", batches, iters, [&] {
      pin::crba(model, data, d.q);
      data.M.triangularView<Eigen::StrictlyLower>() = data.M.transpose();
      keep(data.M.data());
    });
    // forward dynamics: the articulated-body algorithm
    time(robot, "aba", batches, iters, [&] {
      pin::aba(model, data, d.q, d.v, d.tau);
      keep(data.ddq.data());
    });
  }
  return 0;
}
