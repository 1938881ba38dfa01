// adaptive_port.cpp -- the Chapter 18, Lesson 5 case study in C++17.
//
// Integrates the matched plant and the hidden-actuator plant under the same
// certainty-equivalence adaptive controller with a fixed-step fourth-order
// Runge-Kutta method (lesson, Section 13), writes the common CSV schema and
// prints the RMS tracking errors the way the lesson does.
//
// Build: g++ -std=c++17 -O2 adaptive_port.cpp -o adaptive_port
// Run:   ./adaptive_port [--config FILE] [--out FILE.csv] [NAME=VALUE ...]
//
// The configuration file holds "name = value" lines ('#' starts a comment);
// NAME=VALUE arguments override it.  Exit status 0 on success, 2 on bad input.

#include <array>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <limits>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

struct Configuration {
    std::map<std::string, double> values{
        {"dt", 0.001},
        {"final_time", 20.0},
        {"theta1", 0.8},
        {"theta2", -0.4},
        {"feedback_gain", 3.0},
        {"gamma1", 4.0},
        {"gamma2", 1.5},
        {"actuator_time_constant", 0.12},
        {"leakage", 0.0},
        {"state_limit", 25.0},
        {"x0", 0.25},
        {"theta1_hat0", 0.0},
        {"theta2_hat0", 0.0},
        {"disturbance_amplitude", 0.08},  // acts on the hidden plant only, as in the lesson
        {"disturbance_frequency", 4.0},
        {"reference_amplitude", 0.6},
        {"reference_frequency", 0.5},
    };

    double operator[](const std::string& name) const { return values.at(name); }

    void assign(const std::string& name, const std::string& text) {
        if (values.find(name) == values.end()) {
            std::string allowed;
            for (const auto& item : values) allowed += (allowed.empty() ? "" : ", ") + item.first;
            throw std::invalid_argument("unknown parameter `" + name + "`; allowed: " + allowed);
        }
        std::size_t used = 0;
        double value = 0.0;
        try {
            value = std::stod(text, &used);
        } catch (const std::exception&) {
            used = 0;
        }
        if (used == 0 || used != text.size() || !std::isfinite(value)) {
            throw std::invalid_argument("`" + name + "` must be a finite number; got '" + text + "'");
        }
        values[name] = value;
    }
};

using State = std::array<double, 4>;  // x, z, theta1_hat, theta2_hat

struct Result {
    std::vector<double> time, reference, x, theta1_hat, theta2_hat, command;
};

std::string trim(const std::string& text) {
    const auto first = text.find_first_not_of(" \t\r\n");
    if (first == std::string::npos) return "";
    const auto last = text.find_last_not_of(" \t\r\n");
    return text.substr(first, last - first + 1);
}

void assign_pair(Configuration& cfg, const std::string& pair) {
    const auto equals = pair.find('=');
    if (equals == std::string::npos) {
        throw std::invalid_argument("`" + pair + "` is not an assignment; write NAME=VALUE");
    }
    cfg.assign(trim(pair.substr(0, equals)), trim(pair.substr(equals + 1)));
}

void read_config_file(Configuration& cfg, const std::string& path) {
    std::ifstream stream(path);
    if (!stream) throw std::invalid_argument("cannot read configuration file " + path);
    std::string line;
    while (std::getline(stream, line)) {
        line = trim(line.substr(0, line.find('#')));
        if (!line.empty()) assign_pair(cfg, line);
    }
}

// The control law u_c = -theta_hat^T phi + r' - k e with phi = [x, x^3] (Section 11).
double command(double t, const State& s, const Configuration& cfg) {
    const double w = cfg["reference_frequency"], a = cfg["reference_amplitude"];
    const double error = s[0] - a * std::sin(w * t);
    return -s[2] * s[0] - s[3] * s[0] * s[0] * s[0] + a * w * std::cos(w * t)
        - cfg["feedback_gain"] * error;
}

State rate(double t, const State& s, const Configuration& cfg, bool hidden) {
    const double x = s[0], z = s[1], x3 = x * x * x;
    const double error = x - cfg["reference_amplitude"] * std::sin(cfg["reference_frequency"] * t);
    const double u = command(t, s, cfg);
    State d{};
    d[2] = cfg["gamma1"] * x * error - cfg["leakage"] * s[2];
    d[3] = cfg["gamma2"] * x3 * error - cfg["leakage"] * s[3];
    if (hidden) {
        const double disturbance =
            cfg["disturbance_amplitude"] * std::sin(cfg["disturbance_frequency"] * t);
        d[0] = cfg["theta1"] * x + cfg["theta2"] * x3 + z + disturbance;
        d[1] = (u - z) / cfg["actuator_time_constant"];
    } else {
        d[0] = cfg["theta1"] * x + cfg["theta2"] * x3 + u;
        d[1] = 0.0;
    }
    return d;
}

State shifted(const State& s, const State& d, double h) {
    State out{};
    for (std::size_t i = 0; i < s.size(); ++i) out[i] = s[i] + h * d[i];
    return out;
}

Result simulate(const Configuration& cfg, bool hidden) {
    const double dt = cfg["dt"];
    const auto count = static_cast<std::size_t>(std::llround(cfg["final_time"] / dt)) + 1U;
    const double nan = std::numeric_limits<double>::quiet_NaN();
    Result r;
    for (auto* v : {&r.time, &r.reference, &r.x, &r.theta1_hat, &r.theta2_hat, &r.command}) {
        v->assign(count, nan);
    }
    for (std::size_t i = 0; i < count; ++i) {
        // The lesson's grid: linspace(0, final_time, count).
        r.time[i] = cfg["final_time"] * static_cast<double>(i) / static_cast<double>(count - 1);
        r.reference[i] =
            cfg["reference_amplitude"] * std::sin(cfg["reference_frequency"] * r.time[i]);
    }
    State s{cfg["x0"], 0.0, cfg["theta1_hat0"], cfg["theta2_hat0"]};
    for (std::size_t i = 0; i < count; ++i) {
        const double t = r.time[i];
        if (!std::isfinite(s[0]) || std::abs(s[0]) > cfg["state_limit"]) {
            break;  // samples from here on stay NaN, as in the lesson
        }
        r.x[i] = s[0];
        r.theta1_hat[i] = s[2];
        r.theta2_hat[i] = s[3];
        r.command[i] = command(t, s, cfg);
        if (i + 1U == count) break;
        const State k1 = rate(t, s, cfg, hidden);
        const State k2 = rate(t + dt / 2, shifted(s, k1, dt / 2), cfg, hidden);
        const State k3 = rate(t + dt / 2, shifted(s, k2, dt / 2), cfg, hidden);
        const State k4 = rate(t + dt, shifted(s, k3, dt), cfg, hidden);
        for (std::size_t j = 0; j < s.size(); ++j) {
            s[j] += dt / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
        }
    }
    return r;
}

double rms_error(const Result& r) {
    double sum = 0.0;
    std::size_t n = 0;
    for (std::size_t i = 0; i < r.x.size(); ++i) {
        if (std::isfinite(r.x[i])) {
            const double e = r.x[i] - r.reference[i];
            sum += e * e;
            ++n;
        }
    }
    return n == 0 ? std::numeric_limits<double>::quiet_NaN() : std::sqrt(sum / n);
}

void write_csv(const std::string& path, const Result& m, const Result& h) {
    std::ofstream out(path);
    if (!out) throw std::runtime_error("cannot write " + path);
    out << std::setprecision(17);
    out << "time,reference,x_matched,x_hidden,theta1_hat_matched,theta2_hat_matched,"
           "theta1_hat_hidden,theta2_hat_hidden,commanded_input_matched,commanded_input_hidden\n";
    for (std::size_t i = 0; i < m.time.size(); ++i) {
        out << m.time[i] << ',' << m.reference[i] << ',' << m.x[i] << ',' << h.x[i] << ','
            << m.theta1_hat[i] << ',' << m.theta2_hat[i] << ',' << h.theta1_hat[i] << ','
            << h.theta2_hat[i] << ',' << m.command[i] << ',' << h.command[i] << '\n';
    }
    if (!out) throw std::runtime_error("failed while writing " + path);
}

}  // namespace

int main(int argc, char** argv) {
    Configuration cfg;
    std::string out_path = "adaptive_port_cpp.csv";
    try {
        for (int i = 1; i < argc; ++i) {
            const std::string arg = argv[i];
            if (arg == "--config" && i + 1 < argc) {
                read_config_file(cfg, argv[++i]);
            } else if (arg == "--out" && i + 1 < argc) {
                out_path = argv[++i];
            } else {
                assign_pair(cfg, arg);
            }
        }
        if (!(cfg["dt"] > 0.0) || !(cfg["final_time"] >= cfg["dt"]) ||
            !(cfg["actuator_time_constant"] > 0.0)) {
            throw std::invalid_argument(
                "need dt > 0, final_time >= dt and actuator_time_constant > 0");
        }
    } catch (const std::exception& error) {
        std::cerr << "adaptive_port: error: " << error.what() << '\n';
        return 2;
    }
    try {
        const Result matched = simulate(cfg, false);
        const Result hidden = simulate(cfg, true);
        write_csv(out_path, matched, hidden);
        std::cout << std::fixed << std::setprecision(6)
                  << "Matched-model RMS error: " << rms_error(matched) << '\n'
                  << "Hidden-actuator RMS error: " << rms_error(hidden) << '\n';
        return 0;
    } catch (const std::exception& error) {
        std::cerr << "adaptive_port: error: " << error.what() << '\n';
        return 1;
    }
}
