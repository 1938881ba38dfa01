// AdaptivePort.java -- the Chapter 18, Lesson 5 case study in Java 17.
//
// Integrates the matched plant and the hidden-actuator plant under the same
// certainty-equivalence adaptive controller with a fixed-step fourth-order
// Runge-Kutta method (lesson, Section 14), writes the common CSV schema and
// prints the RMS tracking errors the way the lesson does.
//
// Build: javac AdaptivePort.java
// Run:   java AdaptivePort [--config FILE] [--out FILE.csv] [NAME=VALUE ...]
//
// The configuration file holds "name = value" lines ('#' starts a comment);
// NAME=VALUE arguments override it.  Exit status 0 on success, 2 on bad input.

import java.io.BufferedWriter;
import java.io.IOException;
import java.nio.charset.StandardCharsets;
import java.nio.file.Files;
import java.nio.file.Path;
import java.util.Arrays;
import java.util.Locale;
import java.util.Map;
import java.util.TreeMap;

public final class AdaptivePort {
    private AdaptivePort() {
    }

    /** Named parameters with the lesson's defaults. */
    static final class Configuration {
        final Map<String, Double> values = new TreeMap<>(Map.ofEntries(
                Map.entry("dt", 0.001),
                Map.entry("final_time", 20.0),
                Map.entry("theta1", 0.8),
                Map.entry("theta2", -0.4),
                Map.entry("feedback_gain", 3.0),
                Map.entry("gamma1", 4.0),
                Map.entry("gamma2", 1.5),
                Map.entry("actuator_time_constant", 0.12),
                Map.entry("leakage", 0.0),
                Map.entry("state_limit", 25.0),
                Map.entry("x0", 0.25),
                Map.entry("theta1_hat0", 0.0),
                Map.entry("theta2_hat0", 0.0),
                // acts on the hidden plant only, as in the lesson
                Map.entry("disturbance_amplitude", 0.08),
                Map.entry("disturbance_frequency", 4.0),
                Map.entry("reference_amplitude", 0.6),
                Map.entry("reference_frequency", 0.5)));

        double get(String name) {
            return values.get(name);
        }

        void assign(String pair) {
            int equals = pair.indexOf('=');
            if (equals < 0) {
                throw new IllegalArgumentException(
                        "`" + pair + "` is not an assignment; write NAME=VALUE");
            }
            String name = pair.substring(0, equals).trim();
            String text = pair.substring(equals + 1).trim();
            if (!values.containsKey(name)) {
                throw new IllegalArgumentException("unknown parameter `" + name + "`; allowed: "
                        + String.join(", ", values.keySet()));
            }
            double value;
            try {
                value = Double.parseDouble(text);
            } catch (NumberFormatException error) {
                value = Double.NaN;
            }
            if (!Double.isFinite(value)) {
                throw new IllegalArgumentException(
                        "`" + name + "` must be a finite number; got '" + text + "'");
            }
            values.put(name, value);
        }

        void readFile(Path path) throws IOException {
            for (String line : Files.readAllLines(path, StandardCharsets.UTF_8)) {
                int hash = line.indexOf('#');
                String content = (hash >= 0 ? line.substring(0, hash) : line).trim();
                if (!content.isEmpty()) {
                    assign(content);
                }
            }
        }
    }

    /** Samples of one run; NaN after a divergence. */
    static final class Result {
        final double[] time;
        final double[] reference;
        final double[] x;
        final double[] theta1Hat;
        final double[] theta2Hat;
        final double[] command;

        Result(int count) {
            time = new double[count];
            reference = new double[count];
            x = nanArray(count);
            theta1Hat = nanArray(count);
            theta2Hat = nanArray(count);
            command = nanArray(count);
        }

        private static double[] nanArray(int count) {
            double[] values = new double[count];
            Arrays.fill(values, Double.NaN);
            return values;
        }
    }

    /** The control law u_c = -theta_hat^T phi + r' - k e with phi = [x, x^3] (Section 11). */
    static double command(double t, double[] s, Configuration cfg) {
        double a = cfg.get("reference_amplitude");
        double w = cfg.get("reference_frequency");
        double error = s[0] - a * Math.sin(w * t);
        return -s[2] * s[0] - s[3] * s[0] * s[0] * s[0] + a * w * Math.cos(w * t)
                - cfg.get("feedback_gain") * error;
    }

    static double[] rate(double t, double[] s, Configuration cfg, boolean hidden) {
        double x = s[0];
        double x3 = x * x * x;
        double error = x - cfg.get("reference_amplitude") * Math.sin(cfg.get("reference_frequency") * t);
        double u = command(t, s, cfg);
        double[] d = new double[4];
        d[2] = cfg.get("gamma1") * x * error - cfg.get("leakage") * s[2];
        d[3] = cfg.get("gamma2") * x3 * error - cfg.get("leakage") * s[3];
        if (hidden) {
            double disturbance = cfg.get("disturbance_amplitude")
                    * Math.sin(cfg.get("disturbance_frequency") * t);
            d[0] = cfg.get("theta1") * x + cfg.get("theta2") * x3 + s[1] + disturbance;
            d[1] = (u - s[1]) / cfg.get("actuator_time_constant");
        } else {
            d[0] = cfg.get("theta1") * x + cfg.get("theta2") * x3 + u;
            d[1] = 0.0;
        }
        return d;
    }

    static double[] shifted(double[] s, double[] d, double h) {
        double[] out = new double[s.length];
        for (int i = 0; i < s.length; ++i) {
            out[i] = s[i] + h * d[i];
        }
        return out;
    }

    static Result simulate(Configuration cfg, boolean hidden) {
        double dt = cfg.get("dt");
        double finalTime = cfg.get("final_time");
        int count = (int) Math.round(finalTime / dt) + 1;
        Result r = new Result(count);
        for (int i = 0; i < count; ++i) {
            // The lesson's grid: linspace(0, final_time, count).
            r.time[i] = finalTime * i / (count - 1);
            r.reference[i] = cfg.get("reference_amplitude")
                    * Math.sin(cfg.get("reference_frequency") * r.time[i]);
        }
        double[] s = {cfg.get("x0"), 0.0, cfg.get("theta1_hat0"), cfg.get("theta2_hat0")};
        for (int i = 0; i < count; ++i) {
            double t = r.time[i];
            if (!Double.isFinite(s[0]) || Math.abs(s[0]) > cfg.get("state_limit")) {
                break; // samples from here on stay NaN, as in the lesson
            }
            r.x[i] = s[0];
            r.theta1Hat[i] = s[2];
            r.theta2Hat[i] = s[3];
            r.command[i] = command(t, s, cfg);
            if (i + 1 == count) {
                break;
            }
            double[] k1 = rate(t, s, cfg, hidden);
            double[] k2 = rate(t + dt / 2, shifted(s, k1, dt / 2), cfg, hidden);
            double[] k3 = rate(t + dt / 2, shifted(s, k2, dt / 2), cfg, hidden);
            double[] k4 = rate(t + dt, shifted(s, k3, dt), cfg, hidden);
            for (int j = 0; j < s.length; ++j) {
                s[j] += dt / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
            }
        }
        return r;
    }

    static double rmsError(Result r) {
        double sum = 0.0;
        int n = 0;
        for (int i = 0; i < r.x.length; ++i) {
            if (Double.isFinite(r.x[i])) {
                double e = r.x[i] - r.reference[i];
                sum += e * e;
                ++n;
            }
        }
        return n == 0 ? Double.NaN : Math.sqrt(sum / n);
    }

    static void writeCsv(Path path, Result m, Result h) throws IOException {
        try (BufferedWriter out = Files.newBufferedWriter(path, StandardCharsets.UTF_8)) {
            out.write("time,reference,x_matched,x_hidden,theta1_hat_matched,theta2_hat_matched,"
                    + "theta1_hat_hidden,theta2_hat_hidden,commanded_input_matched,"
                    + "commanded_input_hidden\n");
            for (int i = 0; i < m.time.length; ++i) {
                double[] row = {m.time[i], m.reference[i], m.x[i], h.x[i], m.theta1Hat[i],
                    m.theta2Hat[i], h.theta1Hat[i], h.theta2Hat[i], m.command[i], h.command[i]};
                StringBuilder line = new StringBuilder();
                for (int j = 0; j < row.length; ++j) {
                    line.append(j == 0 ? "" : ",").append(Double.toString(row[j]));
                }
                out.write(line.append('\n').toString());
            }
        }
    }

    public static void main(String[] args) {
        Configuration cfg = new Configuration();
        Path outPath = Path.of("adaptive_port_java.csv");
        try {
            for (int i = 0; i < args.length; ++i) {
                if (args[i].equals("--config") && i + 1 < args.length) {
                    cfg.readFile(Path.of(args[++i]));
                } else if (args[i].equals("--out") && i + 1 < args.length) {
                    outPath = Path.of(args[++i]);
                } else {
                    cfg.assign(args[i]);
                }
            }
            if (!(cfg.get("dt") > 0) || !(cfg.get("final_time") >= cfg.get("dt"))
                    || !(cfg.get("actuator_time_constant") > 0)) {
                throw new IllegalArgumentException(
                        "need dt > 0, final_time >= dt and actuator_time_constant > 0");
            }
        } catch (IOException | IllegalArgumentException error) {
            System.err.println("AdaptivePort: error: " + error.getMessage());
            System.exit(2);
        }
        try {
            Result matched = simulate(cfg, false);
            Result hidden = simulate(cfg, true);
            writeCsv(outPath, matched, hidden);
            System.out.printf(Locale.ROOT, "Matched-model RMS error: %.6f%n", rmsError(matched));
            System.out.printf(Locale.ROOT, "Hidden-actuator RMS error: %.6f%n", rmsError(hidden));
        } catch (IOException error) {
            System.err.println("AdaptivePort: error: " + error.getMessage());
            System.exit(1);
        }
    }
}
