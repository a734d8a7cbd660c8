// Classic RK4 over pinocchio::aba, in C++: what a compiled loop over Pinocchio's own forward
// dynamics gives on this machine (benchmarks/pinocchio_cpp.py writes the model, builds this
// and runs it). Reads the model file named by argv[1]:
//   line 1: n, gravity (3), then h, steps, rounds, then q0 (n) and qd0 (n)
//   then one line per joint: kind (0 revolute about z, 1 prismatic along z), the joint's
//   placement in its parent (R row by row, 9; p, 3), the link's mass, centre of mass (3),
//   inertia about it (3x3, 9) and the joint's armature.
// Prints: the final q and qd, then the median and best time of one run, in seconds, and
// the time of one aba call in seconds.
#include <pinocchio/multibody.hpp>
#include <pinocchio/algorithm/aba.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <vector>

using Eigen::VectorXd;

int main(int argc, char **argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: rk4_pinocchio MODEL_FILE\n");
    return 2;
  }
  std::ifstream in(argv[1]);
  int n, steps, rounds;
  double gx, gy, gz, h;
  in >> n >> gx >> gy >> gz >> h >> steps >> rounds;
  VectorXd q0(n), qd0(n), armature(n);
  for (int j = 0; j < n; ++j) in >> q0[j];
  for (int j = 0; j < n; ++j) in >> qd0[j];
  pinocchio::Model model;
  pinocchio::JointIndex parent = 0;
  for (int j = 0; j < n; ++j) {
    int kind;
    double v[25];
    in >> kind;
    for (double &x : v) in >> x;
    Eigen::Matrix3d R, I;
    R << v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8];
    I << v[16], v[17], v[18], v[19], v[20], v[21], v[22], v[23], v[24];
    const pinocchio::SE3 placement(R, Eigen::Vector3d(v[9], v[10], v[11]));
    const std::string name = "joint" + std::to_string(j + 1);
    parent = kind == 0 ? model.addJoint(parent, pinocchio::JointModelRZ(), placement, name)
                       : model.addJoint(parent, pinocchio::JointModelPZ(), placement, name);
    model.appendBodyToJoint(parent, pinocchio::Inertia(v[12], Eigen::Vector3d(v[13], v[14], v[15]), I));
    in >> armature[j];
  }
  if (!in) {
    std::fprintf(stderr, "rk4_pinocchio: %s is not a model file\n", argv[1]);
    return 2;
  }
  model.armature = armature;
  model.gravity.linear(Eigen::Vector3d(gx, gy, gz));
  pinocchio::Data data(model);
  const VectorXd tau = VectorXd::Zero(n);
  VectorXd q, v;
  std::vector<double> times;
  for (int r = 0; r < rounds; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    q = q0;
    v = qd0;
    for (int k = 0; k < steps; ++k) {
      const VectorXd a1 = pinocchio::aba(model, data, q, v, tau);
      const VectorXd q2 = q + h / 2 * v, v2 = v + h / 2 * a1;
      const VectorXd a2 = pinocchio::aba(model, data, q2, v2, tau);
      const VectorXd q3 = q + h / 2 * v2, v3 = v + h / 2 * a2;
      const VectorXd a3 = pinocchio::aba(model, data, q3, v3, tau);
      const VectorXd q4 = q + h * v3, v4 = v + h * a3;
      const VectorXd a4 = pinocchio::aba(model, data, q4, v4, tau);
      q += h / 6 * (v + 2 * v2 + 2 * v3 + v4);
      v += h / 6 * (a1 + 2 * a2 + 2 * a3 + a4);
    }
    times.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  std::sort(times.begin(), times.end());
  const int calls = 100000;
  VectorXd acc;
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < calls; ++i) acc = pinocchio::aba(model, data, q0, qd0, tau);
  const double one = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / calls;
  for (int j = 0; j < n; ++j) std::printf("%.17g ", q[j]);
  for (int j = 0; j < n; ++j) std::printf("%.17g ", v[j]);
  std::printf("\n%.9g %.9g %.9g\n", times[times.size() / 2], times[0], one);
  return 0;
}
