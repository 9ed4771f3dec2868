#include "walker/hal/drive_link.hpp"

namespace walker::hal {

using protocol::FrameError;

int DriveLink::drain() noexcept {
  int ours = 0;
  for (int i = 0; i < kMaxFramesPerCall; ++i) {
    protocol::CanFrame f;
    if (bus_.receive(f) != IoStatus::kOk) break;
    const std::int64_t now = clock_.nowNs();
    FrameError e = FrameError::kWrongId;
    switch (f.extended ? 0U : f.id) {
      case protocol::kDriveFeedbackId: {
        protocol::DriveFeedbackFrame m;
        e = protocol::decode(f, m);
        if (e == FrameError::kOk) {
          report_.wheel_speed_mps = m.wheel_speed_mps;
          report_.feedback_t_ns = now;
          ++stats_.feedback;
        }
        break;
      }
      case protocol::kDriveStatusId: {
        protocol::DriveStatusFrame m;
        e = protocol::decode(f, m);
        if (e == FrameError::kOk) {
          if (have_status_counter_ && m.counter != static_cast<std::uint8_t>(status_counter_ + 1))
            ++stats_.status_counter_gaps;
          have_status_counter_ = true;
          status_counter_ = m.counter;
          report_.status = m;
          report_.status_t_ns = now;
          ++stats_.status;
        }
        break;
      }
      case protocol::kDriveFaultId: {
        protocol::DriveFaultFrame m;
        e = protocol::decode(f, m);
        if (e == FrameError::kOk) {
          report_.last_fault = m;
          report_.fault_t_ns = now;
          ++stats_.faults;
        }
        break;
      }
      default:
        break;
    }
    if (e == FrameError::kOk) {
      ++ours;
    } else if (e == FrameError::kWrongId) {
      ++stats_.foreign_frames;
    } else {
      ++stats_.bad_frames;
    }
  }
  return ours;
}

IoStatus DriveLink::write(const Vec4& force_n, std::uint8_t mode, bool enable) noexcept {
  protocol::CanFrame command;
  bool saturated = false;
  if (protocol::encode(protocol::WheelCommandFrame{force_n}, command, &saturated) !=
      FrameError::kOk) {
    ++stats_.refused;
    return IoStatus::kError;
  }
  if (saturated) ++stats_.saturated;
  protocol::CanFrame heartbeat;
  protocol::encode(protocol::HeartbeatFrame{heartbeat_counter_, mode, enable}, heartbeat);
  ++heartbeat_counter_;
  const IoStatus a = bus_.send(command);
  const IoStatus b = bus_.send(heartbeat);
  ++stats_.commands;
  if (a != IoStatus::kOk || b != IoStatus::kOk) {
    ++stats_.send_failures;
    return a != IoStatus::kOk ? a : b;
  }
  return IoStatus::kOk;
}

}  // namespace walker::hal
