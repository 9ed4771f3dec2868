// walkerctl can-frame: the wheel-bus messages of config/walker.dbc by hand, in can-utils'
// cansend/candump notation (ID#HEX), for bench work with cansend/candump and for checking the
// codec against other DBC tools (tests/interop/canmatrix_dbc.py).
//   walkerctl can-frame encode WheelCommand 10 -10 0 5      → 100#E80318FC0000F401
//   walkerctl can-frame decode 181#05010000                  → {"name":"DriveStatus",...}
// Without values, lines are read from standard input (one message or frame per line).
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "walker/protocol/wheel_frames.hpp"

namespace walker::ctl {

namespace {

struct BadInput : std::runtime_error {
  using std::runtime_error::runtime_error;
};

std::string toCansend(const protocol::CanFrame& f) {
  std::ostringstream s;
  s << std::uppercase << std::hex << std::setfill('0') << std::setw(f.extended ? 8 : 3) << f.id
    << '#';
  for (std::uint8_t i = 0; i < f.dlc; ++i)
    s << std::setw(2) << static_cast<int>(f.data[i]);
  return s.str();
}

protocol::CanFrame fromCansend(const std::string& text) {
  // candump -L lines end with the frame: "(1.0) can0 100#E803..."; take the last field.
  std::string t =
      text.substr(text.find_last_of(' ') == std::string::npos ? 0 : text.find_last_of(' ') + 1);
  const auto hash = t.find('#');
  if (hash == std::string::npos || (hash != 3 && hash != 8))
    throw BadInput("\"" + text + "\": expected ID#DATA with a 3- or 8-digit hex id");
  protocol::CanFrame f;
  f.extended = hash == 8;
  const std::string data = t.substr(hash + 1);
  if (data.size() % 2 != 0 || data.size() > 16 ||
      t.find_first_not_of("0123456789abcdefABCDEF#") != std::string::npos)
    throw BadInput("\"" + text + "\": data must be 0-8 bytes of hex");
  f.id = static_cast<std::uint32_t>(std::stoul(t.substr(0, hash), nullptr, 16));
  f.dlc = static_cast<std::uint8_t>(data.size() / 2);
  for (std::size_t i = 0; i < f.dlc; ++i)
    f.data[i] = static_cast<std::uint8_t>(std::stoul(data.substr(2 * i, 2), nullptr, 16));
  if (!f.valid()) throw BadInput("\"" + text + "\": identifier out of range");
  return f;
}

std::vector<double> numbers(const std::vector<std::string>& words, std::size_t count,
                            const std::string& what) {
  if (words.size() != count + 1)
    throw BadInput(what + " takes " + std::to_string(count) + " values, got " +
                   std::to_string(words.size() - 1));
  std::vector<double> v;
  for (std::size_t i = 1; i < words.size(); ++i) {
    std::size_t used = 0;
    double x = 0;
    try {
      x = std::stod(words[i], &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != words[i].size()) throw BadInput(what + ": \"" + words[i] + "\" is not a number");
    v.push_back(x);
  }
  return v;
}

std::uint8_t byteValue(double x, const std::string& what) {
  if (!(x >= 0 && x <= 255) || x != static_cast<double>(static_cast<int>(x)))
    throw BadInput(what + " must be an integer 0-255");
  return static_cast<std::uint8_t>(x);
}

std::string encodeLine(const std::vector<std::string>& w) {
  if (w.empty()) throw BadInput("empty message");
  const std::string& name = w[0];
  protocol::CanFrame f;
  protocol::FrameError e = protocol::FrameError::kOk;
  if (name == "WheelCommand") {
    const auto v = numbers(w, 4, name);
    e = protocol::encode(protocol::WheelCommandFrame{Vec4(v[0], v[1], v[2], v[3])}, f);
  } else if (name == "DriveFeedback") {
    const auto v = numbers(w, 4, name);
    e = protocol::encode(protocol::DriveFeedbackFrame{Vec4(v[0], v[1], v[2], v[3])}, f);
  } else if (name == "Heartbeat") {
    const auto v = numbers(w, 3, name);
    e = protocol::encode(
        protocol::HeartbeatFrame{byteValue(v[0], "Counter"), byteValue(v[1], "Mode"), v[2] != 0.0},
        f);
  } else if (name == "DriveStatus") {
    const auto v = numbers(w, 4, name);
    e = protocol::encode(
        protocol::DriveStatusFrame{byteValue(v[0], "Counter"),
                                   static_cast<protocol::DriveState>(byteValue(v[1], "State")),
                                   byteValue(v[2], "faults"), byteValue(v[3], "FaultWheels")},
        f);
  } else if (name == "DriveFault") {
    const auto v = numbers(w, 2, name);
    e = protocol::encode(
        protocol::DriveFaultFrame{byteValue(v[0], "FaultWheel"), byteValue(v[1], "faults")}, f);
  } else {
    throw BadInput("unknown message \"" + name +
                   "\" (WheelCommand, Heartbeat, DriveFeedback, DriveStatus, DriveFault)");
  }
  if (e != protocol::FrameError::kOk) throw BadInput(name + ": " + protocol::toString(e));
  return toCansend(f);
}

void faultBits(nlohmann::json& j, std::uint8_t faults) {
  j["Overcurrent"] = (faults & protocol::kFaultOvercurrent) != 0 ? 1 : 0;
  j["Overtemperature"] = (faults & protocol::kFaultOvertemperature) != 0 ? 1 : 0;
  j["EncoderFault"] = (faults & protocol::kFaultEncoder) != 0 ? 1 : 0;
  j["Undervoltage"] = (faults & protocol::kFaultUndervoltage) != 0 ? 1 : 0;
  j["CommandTimeout"] = (faults & protocol::kFaultCommandTimeout) != 0 ? 1 : 0;
}

/// Signal names and physical values exactly as config/walker.dbc names them.
nlohmann::json decodeFrame(const protocol::CanFrame& f) {
  nlohmann::json j;
  j["id"] = f.id;
  protocol::FrameError e = protocol::FrameError::kWrongId;
  switch (f.extended ? 0U : f.id) {
    case protocol::kWheelCommandId: {
      protocol::WheelCommandFrame m;
      if ((e = protocol::decode(f, m)) != protocol::FrameError::kOk) break;
      j["name"] = "WheelCommand";
      for (int i = 0; i < 4; ++i)
        j["Force" + std::to_string(i + 1)] = m.force_n[i];
      break;
    }
    case protocol::kDriveFeedbackId: {
      protocol::DriveFeedbackFrame m;
      if ((e = protocol::decode(f, m)) != protocol::FrameError::kOk) break;
      j["name"] = "DriveFeedback";
      for (int i = 0; i < 4; ++i)
        j["WheelSpeed" + std::to_string(i + 1)] = m.wheel_speed_mps[i];
      break;
    }
    case protocol::kHeartbeatId: {
      protocol::HeartbeatFrame m;
      if ((e = protocol::decode(f, m)) != protocol::FrameError::kOk) break;
      j["name"] = "Heartbeat";
      j["Counter"] = m.counter;
      j["Mode"] = m.mode;
      j["Enable"] = m.enable ? 1 : 0;
      break;
    }
    case protocol::kDriveStatusId: {
      protocol::DriveStatusFrame m;
      if ((e = protocol::decode(f, m)) != protocol::FrameError::kOk) break;
      j["name"] = "DriveStatus";
      j["Counter"] = m.counter;
      j["State"] = static_cast<int>(m.state);
      faultBits(j, m.faults);
      j["FaultWheels"] = m.fault_wheels;
      break;
    }
    case protocol::kDriveFaultId: {
      protocol::DriveFaultFrame m;
      if ((e = protocol::decode(f, m)) != protocol::FrameError::kOk) break;
      j["name"] = "DriveFault";
      j["FaultWheel"] = m.wheel;
      faultBits(j, m.faults);
      break;
    }
    default:
      break;
  }
  if (e != protocol::FrameError::kOk) j["error"] = protocol::toString(e);
  return j;
}

std::vector<std::string> split(const std::string& line) {
  std::istringstream s(line);
  std::vector<std::string> w;
  for (std::string x; s >> x;)
    w.push_back(x);
  return w;
}

int run(const std::string& mode, const std::vector<std::string>& args) {
  std::vector<std::vector<std::string>> inputs;
  if (!args.empty()) {
    if (mode == "encode")
      inputs.push_back(args);
    else
      for (const auto& a : args)
        inputs.push_back({a});
  } else {
    for (std::string line; std::getline(std::cin, line);)
      if (!split(line).empty())
        inputs.push_back(mode == "encode" ? split(line) : std::vector<std::string>{line});
  }
  int lineno = 0;
  for (const auto& in : inputs) {
    ++lineno;
    try {
      if (mode == "encode")
        std::cout << encodeLine(in) << "\n";
      else
        std::cout << decodeFrame(fromCansend(in[0])).dump() << "\n";
    } catch (const BadInput& e) {
      std::cerr << "walkerctl: can-frame " << mode << ": input " << lineno << ": " << e.what()
                << "\n";
      return kExitUsage;
    }
  }
  return kExitOk;
}

}  // namespace

void addCanFrameCommand(CLI::App& app, Action& run_action) {
  auto mode = std::make_shared<std::string>();
  auto args = std::make_shared<std::vector<std::string>>();
  CLI::App* c = app.add_subcommand(
      "can-frame",
      "encode / decode the wheel-bus messages of config/walker.dbc (cansend notation)");
  c->add_option("mode", *mode, "encode | decode")
      ->required()
      ->check(CLI::IsMember({"encode", "decode"}));
  c->add_option("values", *args,
                "encode: MESSAGE VALUE...; decode: ID#HEX...; none: lines from standard input");
  c->allow_extras(false);
  c->positionals_at_end(false);
  c->callback(
      [mode, args, &run_action] { run_action = [mode, args] { return run(*mode, *args); }; });
}

}  // namespace walker::ctl
