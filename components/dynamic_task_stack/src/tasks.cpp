#include "foothold/stack/tasks.hpp"

#include <algorithm>
#include <string>

namespace foothold::stack {

PdTask::PdTask(double kp, Eigen::VectorXd axes) : kp_(kp), kv_(2.0 * std::sqrt(kp)), size_(axes.size()) {
  if (!(kp > 0.0) || !std::isfinite(kp))
    throw std::invalid_argument("PD task: kp must be positive and finite, got " + std::to_string(kp));
  int count = 0;
  for (Eigen::Index i = 0; i < axes.size(); ++i) count += axes[i] != 0.0;
  if (count == 0) throw std::invalid_argument("PD task: no axis selected");
  selected_.resize(count);
  for (Eigen::Index i = 0, k = 0; i < axes.size(); ++i)
    if (axes[i] != 0.0) selected_[k++] = static_cast<int>(i);
}

Eigen::VectorXd PdTask::reference(const Eigen::VectorXd& error, const Eigen::VectorXd& rate) const {
  if (error.size() != size_ || rate.size() != size_)
    throw std::invalid_argument("PD task: error of size " + std::to_string(error.size()) +
                                ", expected " + std::to_string(size_));
  Eigen::VectorXd out(selected_.size());
  for (Eigen::Index k = 0; k < selected_.size(); ++k)
    out[k] = -kp_ * error[selected_[k]] - kv_ * rate[selected_[k]];
  return out;
}

Eigen::MatrixXd PdTask::select(const Eigen::MatrixXd& full) const {
  Eigen::MatrixXd out(selected_.size(), full.cols());
  for (Eigen::Index k = 0; k < selected_.size(); ++k) out.row(k) = full.row(selected_[k]);
  return out;
}

Eigen::Vector3d InterpolationTask::reference(const Eigen::Vector3d& x0, const Eigen::Vector3d& v0,
                                             const Eigen::Vector3d& x_final,
                                             const Eigen::Vector3d& v_final, double time_left) {
  if (time_left < hold_below_) return previous_;
  const double T = time_left;
  previous_ = 6.0 * (x_final - x0) / (T * T) - 2.0 * (v_final + 2.0 * v0) / T;
  return previous_;
}

void SwingFootTask::start(const Eigen::Vector3d& lift_off, const Eigen::Vector3d& landing,
                          double t_lift, double t_land) {
  if (!(t_land > t_lift)) throw std::invalid_argument("swing foot: landing time before lift-off");
  lift_off_ = lift_off;
  landing_ = landing;
  t_lift_ = t_lift;
  t_land_ = t_land;
  interpolation_.reset();
}

Eigen::Vector3d SwingFootTask::mid_point() const {
  Eigen::Vector3d mid = 0.5 * (lift_off_ + landing_);
  mid.z() = std::max(lift_off_.z(), landing_.z()) + step_height_;
  return mid;
}

Eigen::Vector3d SwingFootTask::reference(double t, const Eigen::Vector3d& x, const Eigen::Vector3d& v) {
  const double t_mid = 0.5 * (t_lift_ + t_land_);
  if (t < t_mid) {
    // Through the mid point with the average horizontal velocity and no vertical velocity.
    Eigen::Vector3d v_mid = (landing_ - lift_off_) / (t_land_ - t_lift_);
    v_mid.z() = 0.0;
    return interpolation_.reference(x, v, mid_point(), v_mid, t_mid - t);
  }
  return interpolation_.reference(x, v, landing_, Eigen::Vector3d::Zero(), t_land_ - t);
}

}  // namespace foothold::stack
