(* adaptive_port_rk4.wl -- the Chapter 18, Lesson 5 case study in the Wolfram Language,
   with an explicit fixed-step RK4.

   Runs in Mathics3 (the open-source interpreter, which has no NDSolve) and in
   Mathematica.  The step is the lesson notebook's largest step,
   h = final_time * MaxStepFraction = final_time / 2000 (Section 16), unless
   "dt=..." is given; the output grid is the step grid.

   Arguments, as a list of strings: "--out" FILE, "--config" FILE, "name=value" ...
   Mathics3:      mathics -q -c 'portArguments = {"--out", "x.csv"}; Get["adaptive_port_rk4.wl"]'
                  (Mathics evaluates -f before -c, so the script is loaded with Get)
   wolframscript: wolframscript -file adaptive_port_rk4.wl --out x.csv
   Writes the common CSV schema and prints the RMS errors as the lesson does. *)

(* Mathics3 counts evaluation steps across the whole loop against $IterationLimit
   (4096 by default) and aborts after about 800 RK4 steps; Mathematica is unaffected.
   The limit must be an integer. *)
$IterationLimit = 10^9;

portDefaults = <|
  "dt" -> Automatic, "final_time" -> 20.0, "theta1" -> 0.8, "theta2" -> -0.4,
  "feedback_gain" -> 3.0, "gamma1" -> 4.0, "gamma2" -> 1.5,
  "actuator_time_constant" -> 0.12, "leakage" -> 0.0, "state_limit" -> 25.0,
  "x0" -> 0.25, "theta1_hat0" -> 0.0, "theta2_hat0" -> 0.0,
  (* acts on the hidden plant only, as in the lesson *)
  "disturbance_amplitude" -> 0.08, "disturbance_frequency" -> 4.0,
  "reference_amplitude" -> 0.6, "reference_frequency" -> 0.5|>;

portFail[message_String] := (WriteString["stderr", "adaptive_port_rk4: error: " <> message <> "\n"];
  Exit[2]);

numberPattern = RegularExpression["[+-]?([0-9]+\\.?[0-9]*|\\.[0-9]+)([eE][+-]?[0-9]+)?"];

portAssign[cfg_Association, pair_String] := Module[{at, name, text, value},
  at = StringPosition[pair, "="];
  If[at === {}, portFail["`" <> pair <> "` is not an assignment; write NAME=VALUE"]];
  name = StringTrim[StringTake[pair, at[[1, 1]] - 1]];
  text = StringTrim[StringDrop[pair, at[[1, 1]]]];
  If[! KeyExistsQ[cfg, name],
    portFail["unknown parameter `" <> name <> "`; allowed: " <>
      StringRiffle[Sort[Keys[cfg]], ", "]]];
  If[! StringMatchQ[text, numberPattern],
    portFail["`" <> name <> "` must be a finite number; got '" <> text <> "'"]];
  value = N[ToExpression[StringReplace[text, {"e" -> "*^", "E" -> "*^"}]]];
  Append[cfg, name -> value]];

portConfiguration[arguments_List] := Module[{cfg = portDefaults, out = "adaptive_port_wl.csv", i = 1},
  While[i <= Length[arguments],
    Which[
      arguments[[i]] === "--out" && i < Length[arguments], out = arguments[[i + 1]]; i += 2,
      arguments[[i]] === "--config" && i < Length[arguments],
        Scan[(cfg = portAssign[cfg, #]) &,
          Select[StringTrim[StringReplace[#, RegularExpression["#.*$"] -> ""]] & /@
            ReadList[arguments[[i + 1]], String], # =!= "" &]]; i += 2,
      True, cfg = portAssign[cfg, arguments[[i]]]; i += 1]];
  If[cfg["dt"] === Automatic, cfg = Append[cfg, "dt" -> cfg["final_time"]/2000.]];
  If[! (cfg["dt"] > 0 && cfg["final_time"] >= cfg["dt"] && cfg["actuator_time_constant"] > 0),
    portFail["need dt > 0, final_time >= dt and actuator_time_constant > 0"]];
  {cfg, out}];

(* Both scenarios are integrated together: every quantity is a pair {matched, hidden},
   so one evaluation of the right-hand side serves both (Mathics3 evaluates slowly, and
   its cost is per evaluation, not per element).  hid = {0, 1} selects the input channel:
   u_c itself (matched) or the hidden actuator state z with the disturbance (hidden). *)
portRates[cfg_Association] := With[{th1 = cfg["theta1"], th2 = cfg["theta2"],
    k = cfg["feedback_gain"], g1 = cfg["gamma1"], g2 = cfg["gamma2"],
    tau = cfg["actuator_time_constant"], sig = cfg["leakage"],
    da = cfg["disturbance_amplitude"], dw = cfg["disturbance_frequency"],
    ra = cfg["reference_amplitude"], rw = cfg["reference_frequency"], hid = {0., 1.}},
  {(* u_c = -theta_hat . phi + r' - k e with phi = {x, x^3} (Section 11) *)
   Function[{t, x, a, b}, -a x - b x^3 + ra rw Cos[rw t] - k (x - ra Sin[rw t])],
   Function[{t, x, z, a, b, active}, Block[{e, u, x3},
     x3 = x^3; e = x - ra Sin[rw t];
     u = -a x - b x3 + ra rw Cos[rw t] - k e;
     (active #) & /@ {th1 x + th2 x3 + hid (z + da Sin[dw t]) + (1 - hid) u,
       hid (u - z)/tau, g1 x e - sig a, g2 x3 e - sig b}]]}];

(* Fixed-step RK4 of both scenarios, each sample written to the CSV as it is reached.
   A scenario whose |x| exceeds state_limit is frozen (its rates multiplied by 0) and its
   samples from then on are nan, as in the lesson.  Nothing is kept but the current
   state and the running sums of the RMS: Mathics3 aborts on operations over lists of
   thousands of entries ($IterationLimit), so the loop builds none.
   Returns the RMS errors {matched, hidden}. *)
portStream[cfg_Association, stream_] := Module[{h = cfg["dt"], limit = cfg["state_limit"],
    command, rate, s, active = {1., 1.}, k1, k2, k3, k4, t, r, u, n, sums = {0., 0.},
    counts = {0., 0.}, shown},
  {command, rate} = portRates[cfg];
  n = Round[cfg["final_time"]/h] + 1;
  s = N[{{cfg["x0"], cfg["x0"]}, {0., 0.}, {cfg["theta1_hat0"], cfg["theta1_hat0"]},
    {cfg["theta2_hat0"], cfg["theta2_hat0"]}}];
  Do[
    t = N[cfg["final_time"] (i - 1)/(n - 1)];  (* the lesson's grid, linspace(0, T, n) *)
    r = cfg["reference_amplitude"] Sin[cfg["reference_frequency"] t];
    active = active {Boole[Abs[s[[1, 1]]] <= limit], Boole[Abs[s[[1, 2]]] <= limit]};
    u = command[t, s[[1]], s[[3]], s[[4]]];
    shown[v_, j_] := If[active[[j]] > 0, v, Indeterminate];
    WriteString[stream, portRow[{t, r, shown[s[[1, 1]], 1], shown[s[[1, 2]], 2],
      shown[s[[3, 1]], 1], shown[s[[4, 1]], 1], shown[s[[3, 2]], 2], shown[s[[4, 2]], 2],
      shown[u[[1]], 1], shown[u[[2]], 2]}], "\n"];
    sums = sums + active (s[[1]] - r)^2; counts = counts + active;
    If[i < n,
      k1 = rate[t, Sequence @@ s, active];
      k2 = rate[t + h/2, Sequence @@ (s + h/2 k1), active];
      k3 = rate[t + h/2, Sequence @@ (s + h/2 k2), active];
      k4 = rate[t + h, Sequence @@ (s + h k3), active];
      s = s + h/6 (k1 + 2 k2 + 2 k3 + k4)],
    {i, n}];
  Sqrt[sums/counts]];

portRms[xs_List, refs_List] := Module[{pairs = Select[Transpose[{xs, refs}], NumberQ[#[[1]]] &]},
  Sqrt[Mean[(pairs[[All, 1]] - pairs[[All, 2]])^2]]];

(* x >= 0 with exactly six decimals, like C's %.6f (Mathics3's NumberForm drops
   trailing zeros). *)
portFixed6[x_?NumberQ] := Module[{n = Round[x 10^6]},
  ToString[Quotient[n, 10^6]] <> "." <> StringJoin[Table["0", {6 - StringLength[ToString[Mod[n, 10^6]]]}]] <>
    ToString[Mod[n, 10^6]]];

(* One row as CSV text: InputForm keeps 16 significant digits; "*^" becomes "e", a
   precision mark is dropped, Indeterminate becomes nan.  A row is formatted whole,
   since each string operation is slow in Mathics3. *)
portRow[values_List] := StringReplace[ToString[N[values], InputForm],
  {"{" -> "", "}" -> "", " " -> "", "*^" -> "e", "Indeterminate" -> "nan",
   RegularExpression["`[0-9.]*"] -> ""}];

portHeader = "time,reference,x_matched,x_hidden,theta1_hat_matched,theta2_hat_matched," <>
  "theta1_hat_hidden,theta2_hat_hidden,commanded_input_matched,commanded_input_hidden\n";

portMain[arguments_List] := Module[{cfg, out, stream, rms},
  {cfg, out} = portConfiguration[arguments];
  stream = OpenWrite[out];
  WriteString[stream, portHeader];
  rms = portStream[cfg, stream];
  Close[stream];
  Print["Matched-model RMS error: ", portFixed6[rms[[1]]]];
  Print["Hidden-actuator RMS error: ", portFixed6[rms[[2]]]]];

(* adaptive_port_ndsolve.wls loads this file for its helpers and sets portSkipMain. *)
If[portSkipMain =!= True,
  portMain[If[Head[portArguments] === List, portArguments, Rest[$ScriptCommandLine]]]];
