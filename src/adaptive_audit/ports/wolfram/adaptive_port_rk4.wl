(* adaptive_port_rk4.wl -- the Chapter 18, Lesson 5 case study in the Wolfram Language,
   with an explicit fixed-step RK4.

   Runs in Mathics3 (the open-source interpreter, which has no NDSolve) and in
   Mathematica.  The step is the lesson notebook's largest step,
   h = final_time * MaxStepFraction = final_time / 2000 (Section 16), unless
   "dt=..." is given; the output grid is the step grid.  In Mathics3 a run takes well
   under a minute when llvmlite is installed (its Compile makes machine code of the RK4
   step; see portScenario), several minutes without it.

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

(* The lesson's closed loop (Sections 11-12) for one scenario, as the rates of the state
   s = {x, z, theta1_hat, theta2_hat}.  z is the hidden actuator's state: in the matched
   scenario u_c drives the plant and z stays 0; in the hidden one z lags u_c with the time
   constant tau, and the disturbance acts on the plant.  The arguments may be numbers or
   symbols (portScenario uses both). *)
portCommand[cfg_Association][t_, x_, a_, b_] := With[{k = cfg["feedback_gain"],
    ra = cfg["reference_amplitude"], rw = cfg["reference_frequency"]},
  (* u_c = -theta_hat . phi + r' - k e with phi = {x, x^3}, r = ra Sin[rw t], e = x - r *)
  -a x - b x^3 + ra rw Cos[rw t] - k (x - ra Sin[rw t])];

portRates[cfg_Association, hidden_][t_, {x_, z_, a_, b_}] := With[{th1 = cfg["theta1"],
    th2 = cfg["theta2"], g1 = cfg["gamma1"], g2 = cfg["gamma2"],
    tau = cfg["actuator_time_constant"], sig = cfg["leakage"],
    da = cfg["disturbance_amplitude"], dw = cfg["disturbance_frequency"],
    e = x - cfg["reference_amplitude"] Sin[cfg["reference_frequency"] t],
    u = portCommand[cfg][t, x, a, b]},
  If[hidden,
    {th1 x + th2 x^3 + z + da Sin[dw t], (u - z)/tau, g1 x e - sig a, g2 x^3 e - sig b},
    {th1 x + th2 x^3 + u, 0., g1 x e - sig a, g2 x^3 e - sig b}]];

(* One step of the classical fourth-order Runge-Kutta method, from s at time t. *)
portRk4Step[rates_, h_, t_, s_] := Module[{k1, k2, k3, k4},
  k1 = rates[t, s];
  k2 = rates[t + h/2, s + h/2 k1];
  k3 = rates[t + h/2, s + h/2 k2];
  k4 = rates[t + h, s + h k3];
  s + h/6 (k1 + 2 k2 + 2 k3 + k4)];

(* Mathics3 evaluates every arithmetic operation on its own, at a fraction of a
   millisecond each, so 2000 steps of portRk4Step with numbers take minutes.  Instead
   the step is evaluated once with symbols, which writes it out as one formula per state
   component in (t, x, z, a, b), and each formula is compiled: with llvmlite installed,
   Mathics3's Compile turns it into machine code, and a step costs four calls
   (Mathematica compiles it too).  Without llvmlite, Compile would hand the formulas back
   to the interpreter, which is slower still, so the step is then taken with numbers as
   written above, with a note on stderr.
   Returns {advance, command}: advance[t, x, z, a, b] is the state one step later,
   command[t, x, z, a, b] the commanded input u_c.  The compiled functions are kept in
   local symbols and called by name: Mathics3 would evaluate a compiled function's
   formula again wherever the function itself is pasted into an expression. *)
portScenario[cfg_Association, hidden_] := Module[{t, x, z, a, b, h = cfg["dt"],
    rates = portRates[cfg, hidden], formulas, stepX, stepZ, stepA, stepB, input},
  formulas = Append[portRk4Step[rates, h, t, {x, z, a, b}], portCommand[cfg][t, x, a, b]];
  {stepX, stepZ, stepA, stepB, input} = Table[With[{formula = formulas[[j]]},
    Compile[{{t, _Real}, {x, _Real}, {z, _Real}, {a, _Real}, {b, _Real}}, formula]], {j, 5}];
  If[portMachineCodeQ[stepX],
    {Function[{t, x, z, a, b}, {stepX[t, x, z, a, b], stepZ[t, x, z, a, b],
       stepA[t, x, z, a, b], stepB[t, x, z, a, b]}],
     input},
    portNote["Mathics3's Compile made no machine code (is llvmlite installed?); " <>
      "the interpreter takes the RK4 steps, which takes several minutes"];
    {Function[{t, x, z, a, b}, portRk4Step[rates, h, t, {x, z, a, b}]],
     Function[{t, x, z, a, b}, portCommand[cfg][t, x, a, b]]}]];

(* Mathics3 shows in a compiled function's last part what Compile made of it:
   -CompiledCode- (machine code, from llvmlite) or -PythonizedCode- (the interpreter).
   Mathematica always compiles. *)
portMachineCodeQ[f_] := ! StringContainsQ[ToString[Last[f]], "PythonizedCode"];

portNote[message_String] := WriteString["stderr", "adaptive_port_rk4: note: " <> message <> "\n"];

(* Fixed-step RK4 of both scenarios on the lesson's grid linspace(0, final_time, n),
   each sample written to the CSV as it is reached; the state of a scenario is kept in
   the scalars x, z, a = theta1_hat, b = theta2_hat with the suffix m (matched) or
   h (hidden).  Once |x| exceeds state_limit a scenario is frozen and its samples are
   nan, as in the lesson.  Only the running sums of the RMS are kept: Mathics3 evaluates
   a long list again at each access.  Returns the RMS errors {matched, hidden}. *)
portStream[cfg_Association, stream_] := Module[{n, t, r, limit = cfg["state_limit"],
    advanceM, commandM, advanceH, commandH, xm, zm, am, bm, um, xh, zh, ah, bh, uh,
    onM = True, onH = True, sumM = 0., sumH = 0., countM = 0, countH = 0},
  {advanceM, commandM} = portScenario[cfg, False];
  {advanceH, commandH} = portScenario[cfg, True];
  {xm, zm, am, bm} = {xh, zh, ah, bh} =
    N[{cfg["x0"], 0., cfg["theta1_hat0"], cfg["theta2_hat0"]}];
  n = Round[cfg["final_time"]/cfg["dt"]] + 1;
  (* Do over a list: Do[..., {i, n}] compares and adds i symbolically at each pass *)
  Do[
    t = N[cfg["final_time"] (i - 1)/(n - 1)];  (* as numpy's linspace(0, T, n) *)
    r = cfg["reference_amplitude"] Sin[cfg["reference_frequency"] t];
    If[onM && Abs[xm] > limit, onM = False; xm = am = bm = Indeterminate];
    If[onH && Abs[xh] > limit, onH = False; xh = ah = bh = Indeterminate];
    um = If[onM, commandM[t, xm, zm, am, bm], Indeterminate];
    uh = If[onH, commandH[t, xh, zh, ah, bh], Indeterminate];
    WriteString[stream, portRow[{t, r, xm, xh, am, bm, ah, bh, um, uh}], "\n"];
    If[onM, sumM += (xm - r)^2; countM++; {xm, zm, am, bm} = advanceM[t, xm, zm, am, bm]];
    If[onH, sumH += (xh - r)^2; countH++; {xh, zh, ah, bh} = advanceH[t, xh, zh, ah, bh]],
    {i, Range[n]}];
  {Sqrt[sumM/countM], Sqrt[sumH/countH]}];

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
