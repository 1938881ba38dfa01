function adaptive_port(varargin)
% ADAPTIVE_PORT  The Chapter 18, Lesson 5 case study in MATLAB / GNU Octave.
%
%   adaptive_port('--config', FILE, '--out', CSV, 'name=value', ...)
%
% Integrates the matched plant and the hidden-actuator plant under the same
% certainty-equivalence adaptive controller with ode45 (RelTol 1e-8, AbsTol
% 1e-10) and a terminal event at |x| = state_limit (lesson, Section 15), writes
% the common CSV schema and prints the RMS tracking errors as the lesson does.
%
% Written as a function file with subfunctions so that it runs unchanged in
% MATLAB and in Octave (Octave does not accept a script that begins with a
% function definition), and with fprintf instead of table/writetable, which
% Octave lacks.  Bad input ends with an error whose message starts with
% 'adaptive_port: error:'.

    cfg = default_configuration();
    outPath = 'adaptive_port_matlab.csv';
    k = 1;
    while k <= numel(varargin)
        arg = varargin{k};
        if strcmp(arg, '--config') && k < numel(varargin)
            cfg = read_config_file(cfg, varargin{k + 1});
            k = k + 2;
        elseif strcmp(arg, '--out') && k < numel(varargin)
            outPath = varargin{k + 1};
            k = k + 2;
        else
            cfg = assign_pair(cfg, arg);
            k = k + 1;
        end
    end
    if ~(cfg.dt > 0) || ~(cfg.final_time >= cfg.dt) || ~(cfg.actuator_time_constant > 0)
        error('adaptive_port: error: need dt > 0, final_time >= dt and actuator_time_constant > 0');
    end

    count = round(cfg.final_time / cfg.dt) + 1;
    tspan = linspace(0, cfg.final_time, count)';
    y0 = [cfg.x0; 0.0; cfg.theta1_hat0; cfg.theta2_hat0];
    options = odeset('RelTol', 1e-8, 'AbsTol', 1e-10, ...
        'Events', @(t, y) state_limit_event(t, y, cfg));

    matched = run_scenario(cfg, false, tspan, y0, options);
    hidden = run_scenario(cfg, true, tspan, y0, options);
    reference = cfg.reference_amplitude * sin(cfg.reference_frequency * tspan);

    data = [tspan, reference, matched(:, 1), hidden(:, 1), matched(:, 3), matched(:, 4), ...
        hidden(:, 3), hidden(:, 4), matched(:, 5), hidden(:, 5)];
    write_csv(outPath, data);

    fprintf('Matched-model RMS error: %.6f\n', rms_error(matched(:, 1), reference));
    fprintf('Hidden-actuator RMS error: %.6f\n', rms_error(hidden(:, 1), reference));
end

function cfg = default_configuration()
    cfg = struct('dt', 0.001, 'final_time', 20.0, 'theta1', 0.8, 'theta2', -0.4, ...
        'feedback_gain', 3.0, 'gamma1', 4.0, 'gamma2', 1.5, ...
        'actuator_time_constant', 0.12, 'leakage', 0.0, 'state_limit', 25.0, ...
        'x0', 0.25, 'theta1_hat0', 0.0, 'theta2_hat0', 0.0, ...
        'disturbance_amplitude', 0.08, ... % acts on the hidden plant only, as in the lesson
        'disturbance_frequency', 4.0, 'reference_amplitude', 0.6, ...
        'reference_frequency', 0.5);
end

function cfg = assign_pair(cfg, pair)
    equals = strfind(pair, '=');
    if isempty(equals)
        error('adaptive_port: error: `%s` is not an assignment; write NAME=VALUE', pair);
    end
    name = strtrim(pair(1:equals(1) - 1));
    text = strtrim(pair(equals(1) + 1:end));
    if ~isfield(cfg, name)
        allowed = strjoin(sort(fieldnames(cfg))', ', ');
        error('adaptive_port: error: unknown parameter `%s`; allowed: %s', name, allowed);
    end
    value = str2double(text);
    if ~isfinite(value)
        error('adaptive_port: error: `%s` must be a finite number; got ''%s''', name, text);
    end
    cfg.(name) = value;
end

function cfg = read_config_file(cfg, path)
    fid = fopen(path, 'r');
    if fid < 0
        error('adaptive_port: error: cannot read configuration file %s', path);
    end
    cleanup = onCleanup(@() fclose(fid));
    line = fgetl(fid);
    while ischar(line)
        hash = strfind(line, '#');
        if ~isempty(hash)
            line = line(1:hash(1) - 1);
        end
        line = strtrim(line);
        if ~isempty(line)
            cfg = assign_pair(cfg, line);
        end
        line = fgetl(fid);
    end
end

function columns = run_scenario(cfg, hidden, tspan, y0, options)
% Columns x, z, theta1_hat, theta2_hat, u_c on the full grid; NaN after the event.
    [t, y] = ode45(@(t, y) closed_loop(t, y, cfg, hidden), tspan, y0, options);
    columns = nan(numel(tspan), 5);
    n = numel(t);
    if n > 0 && t(end) < tspan(min(n, numel(tspan)))
        n = n - 1; % the last row is the event point, which is off the grid
    end
    columns(1:n, 1:4) = y(1:n, :);
    for i = 1:n
        columns(i, 5) = command(tspan(i), y(i, :)', cfg);
    end
end

function u = command(t, y, cfg)
% u_c = -theta_hat' * phi + r' - k e with phi = [x; x^3] (Section 11).
    a = cfg.reference_amplitude;
    w = cfg.reference_frequency;
    e = y(1) - a * sin(w * t);
    u = -y(3) * y(1) - y(4) * y(1)^3 + a * w * cos(w * t) - cfg.feedback_gain * e;
end

function dy = closed_loop(t, y, cfg, hidden)
    x = y(1);
    e = x - cfg.reference_amplitude * sin(cfg.reference_frequency * t);
    u = command(t, y, cfg);
    dtheta1 = cfg.gamma1 * x * e - cfg.leakage * y(3);
    dtheta2 = cfg.gamma2 * x^3 * e - cfg.leakage * y(4);
    if hidden
        disturbance = cfg.disturbance_amplitude * sin(cfg.disturbance_frequency * t);
        dx = cfg.theta1 * x + cfg.theta2 * x^3 + y(2) + disturbance;
        dz = (u - y(2)) / cfg.actuator_time_constant;
    else
        dx = cfg.theta1 * x + cfg.theta2 * x^3 + u;
        dz = 0.0;
    end
    dy = [dx; dz; dtheta1; dtheta2];
end

function [value, isterminal, direction] = state_limit_event(~, y, cfg)
    value = cfg.state_limit - abs(y(1));
    isterminal = 1;
    direction = -1;
end

function value = rms_error(x, reference)
    finite = isfinite(x);
    value = sqrt(mean((x(finite) - reference(finite)).^2));
end

function write_csv(path, data)
    fid = fopen(path, 'w');
    if fid < 0
        error('adaptive_port: error: cannot write %s', path);
    end
    cleanup = onCleanup(@() fclose(fid));
    fprintf(fid, ['time,reference,x_matched,x_hidden,theta1_hat_matched,', ...
        'theta2_hat_matched,theta1_hat_hidden,theta2_hat_hidden,', ...
        'commanded_input_matched,commanded_input_hidden\n']);
    fprintf(fid, [repmat('%.17g,', 1, 9), '%.17g\n'], data');
end
