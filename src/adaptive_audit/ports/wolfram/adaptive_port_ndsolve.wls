#!/usr/bin/env wolframscript
(* adaptive_port_ndsolve.wls -- the Chapter 18, Lesson 5 case study in Mathematica,
   solved with NDSolveValue as the lesson's notebook does (Section 16): explicit
   Runge-Kutta of order 4, MaxStepFraction 1/2000, and the lesson's output grid
   Subdivide[0, final_time, 4000] (4001 points) on which the RMS is computed.

   Run: wolframscript -file adaptive_port_ndsolve.wls [--out FILE.csv] [--config FILE] [name=value ...]

   Needs Mathematica's NDSolve (wolframscript); Mathics3 has none, and runs
   adaptive_port_rk4.wl instead.  Reuses that file's argument parsing and CSV
   writing, so both ports share one configuration format and one CSV schema. *)

portArguments = Rest[$ScriptCommandLine];
portSkipMain = True;
Get[FileNameJoin[{DirectoryName[$InputFileName], "adaptive_port_rk4.wl"}]];

ndsolveMain[arguments_List] := Module[{cfg, out, simulate, times, refs, matched, hidden,
    stream, samples},
  {cfg, out} = portConfiguration[arguments];
  simulate[hiddenActuator_] := Module[{x, z, a, b, t, input, solution, domainEnd},
    input = -a[t] x[t] - b[t] x[t]^3
      + cfg["reference_amplitude"] cfg["reference_frequency"] Cos[cfg["reference_frequency"] t]
      - cfg["feedback_gain"] (x[t] - cfg["reference_amplitude"] Sin[cfg["reference_frequency"] t]);
    solution = NDSolveValue[{
        x'[t] == cfg["theta1"] x[t] + cfg["theta2"] x[t]^3 +
          If[hiddenActuator, z[t] + cfg["disturbance_amplitude"] Sin[cfg["disturbance_frequency"] t],
            input],
        z'[t] == If[hiddenActuator, (-z[t] + input)/cfg["actuator_time_constant"], 0.],
        a'[t] == cfg["gamma1"] x[t] (x[t] - cfg["reference_amplitude"] Sin[cfg["reference_frequency"] t])
          - cfg["leakage"] a[t],
        b'[t] == cfg["gamma2"] x[t]^3 (x[t] - cfg["reference_amplitude"] Sin[cfg["reference_frequency"] t])
          - cfg["leakage"] b[t],
        x[0] == cfg["x0"], z[0] == 0., a[0] == cfg["theta1_hat0"], b[0] == cfg["theta2_hat0"],
        WhenEvent[Abs[x[t]] > cfg["state_limit"], "StopIntegration"]},
      {x, a, b}, {t, 0., cfg["final_time"]},
      Method -> {"TimeIntegration" -> {"ExplicitRungeKutta", "DifferenceOrder" -> 4}},
      MaxStepFraction -> 1/2000];
    domainEnd = solution[[1]]["Domain"][[1, 2]];
    Table[If[s <= domainEnd,
        With[{xv = solution[[1]][s], av = solution[[2]][s], bv = solution[[3]][s]},
          {xv, av, bv, -av xv - bv xv^3
            + cfg["reference_amplitude"] cfg["reference_frequency"] Cos[cfg["reference_frequency"] s]
            - cfg["feedback_gain"] (xv - cfg["reference_amplitude"] Sin[cfg["reference_frequency"] s])}],
        {Indeterminate, Indeterminate, Indeterminate, Indeterminate}],
      {s, times}]];
  times = N[Subdivide[0., cfg["final_time"], 4000]];
  refs = cfg["reference_amplitude"] Sin[cfg["reference_frequency"] times];
  matched = simulate[False]; hidden = simulate[True];
  stream = OpenWrite[out];
  WriteString[stream, portHeader];
  Do[WriteString[stream, portRow[{times[[i]], refs[[i]],
      matched[[i, 1]], hidden[[i, 1]], matched[[i, 2]], matched[[i, 3]],
      hidden[[i, 2]], hidden[[i, 3]], matched[[i, 4]], hidden[[i, 4]]}], "\n"],
    {i, Length[times]}];
  Close[stream];
  Print["Matched-model RMS error: ", portFixed6[portRms[matched[[All, 1]], refs]]];
  Print["Hidden-actuator RMS error: ", portFixed6[portRms[hidden[[All, 1]], refs]]]];

ndsolveMain[portArguments];
