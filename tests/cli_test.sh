#!/usr/bin/env bash
# End-to-end checks of the program: exit codes, messages naming the JSON path, no partial output.
set -u
bin="$1"; problems="$2"
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
passed=0; failed=0
check() {  # name, condition exit status
  if [ "$2" = 0 ]; then passed=$((passed+1)); else failed=$((failed+1)); echo "FAIL: $1"; fi
}
check_exit() {  # expected exit code, actual exit code, name
  [ "$2" = "$1" ]; check "$3 (got $2)" $?
}

"$bin" analyze "$problems/flapping_blade.json" -o "$work/blade.json" > "$work/out.txt"; rc=$?
check "flapping_blade runs" $rc
grep -q '"d_exponent"' "$work/blade.json"; check "result has d_exponent" $?
grep -q '"chain_rule"' "$work/blade.json"; check "result has chain_rule" $?
grep -q -- "-0.375000 + 1.016222i" "$work/out.txt"; check "summary prints the dominant root" $?

"$bin" analyze "$problems/rotor_body_hover.json" --json > "$work/hover.json"; check "hover runs" $?
python3 -c "import json,sys; d=json.load(open('$work/hover.json')); assert len(d['modes'])==10" 2>/dev/null \
  || grep -c '"exponent"' "$work/hover.json" | grep -q 10
check "hover has 10 modes" $?

printf '{"model": {"type": "flapping_blade", "parameters": {"lock_numbr": 6}}}' > "$work/bad.json"
"$bin" analyze "$work/bad.json" -o "$work/bad_result.json" 2> "$work/err.txt"; rc=$?
check_exit 2 $rc "bad spec exits 2"
grep -q "/model/parameters/lock_numbr" "$work/err.txt"; check "message names the JSON path" $?
[ ! -e "$work/bad_result.json" ]; check "no partial output file" $?

printf '{"model": {"type": "flapping_blade", "parameters": {"lock_number": 6, "lock_number": 12}}}' > "$work/repeated.json"
"$bin" analyze "$work/repeated.json" -o "$work/repeated_result.json" 2> "$work/err.txt"; rc=$?
check_exit 2 $rc "a repeated key exits 2"
grep -q "/model/parameters/lock_number: found the key \"lock_number\" a second time" "$work/err.txt"; check "the repeated key is named at its path" $?
[ ! -e "$work/repeated_result.json" ]; check "no output for a repeated key" $?

printf '{"model": ' > "$work/broken.json"
"$bin" analyze "$work/broken.json" 2>/dev/null; rc=$?
check_exit 2 $rc "syntax error exits 2"
"$bin" analyze "$work/missing.json" 2>/dev/null; rc=$?
check_exit 2 $rc "missing file exits 2"
"$bin" frobnicate 2>/dev/null; rc=$?
check_exit 2 $rc "unknown command exits 2"
# every command's --help (and -h) prints the usage on stdout, exit 0 (it was "unknown option", exit 2)
for c in analyze trim optimize sweep check-gradients plot; do
  for h in --help -h; do
    "$bin" $c $h > "$work/help.txt" 2> "$work/help_err.txt"; rc=$?
    check_exit 0 $rc "$c $h exits 0"
    grep -q "^  $c " "$work/help.txt" && [ ! -s "$work/help_err.txt" ]; check "$c $h prints the usage" $?
  done
done
"$bin" frobnicate --help 2>/dev/null; rc=$?
check_exit 2 $rc "an unknown command's --help exits 2"
printf '{"model": {"type": "flapping_blade"}, "floquet": {"integrator": {"max_steps": 10}}}' > "$work/tiny.json"
"$bin" analyze "$work/tiny.json" -o "$work/tiny_result.json" 2> "$work/err2.txt"; rc=$?
check_exit 1 $rc "integrator failure exits 1"
grep -q "CV_TOO_MUCH_WORK" "$work/err2.txt"; check "integrator failure is named" $?

"$bin" optimize "$problems/optimize_flapping_blade_closed_form.json" -o "$work/opt" > "$work/opt.txt"; rc=$?
check "closed-form optimization exits 0 (got $rc)" $rc
for f in spec.json history.jsonl result.json; do [ -s "$work/opt/$f" ]; check "optimize wrote $f" $?; done
grep -q "lock_number = 10.11928" "$work/opt.txt"; check "optimum gamma* = 16 sqrt(0.4)" $?
# the KKT check: the flap-frequency constraint active, its shadow price 16 * 0.9 / gamma* = 1.42302
grep -q '"first_order_optimal": true' "$work/opt/result.json"; check "optimize reports a first-order optimum" $?
grep -q "active: frequency\[flap\] >= 0.900000, multiplier 1.42e+00" "$work/opt.txt"; check "optimize names the active constraint and its multiplier" $?
"$bin" check-gradients "$problems/optimize_flapping_blade_closed_form.json" -o "$work/cg.json" > "$work/cg.txt"; rc=$?
check "check-gradients passes (got $rc)" $rc
grep -q '"pass": true' "$work/cg.json"; check "check-gradients JSON says pass" $?
# the trimmed rotor's adjoint gradients (Eq. 24 on adaptive panels, N-5) agree with the chain rule and FD
"$bin" check-gradients "$problems/optimize_precone_torque_offset.json" -o "$work/cg_rotor.json" > "$work/cg_rotor.txt"; rc=$?
check "check-gradients passes on the trimmed rotor problem (got $rc)" $rc
printf '{"model": {"type": "flapping_blade"}, "design": {"variables": [{"name": "k_beta", "lower": 1, "upper": 0}]}}' > "$work/badopt.json"
"$bin" optimize "$work/badopt.json" -o "$work/badopt" 2> "$work/err3.txt"; rc=$?
check_exit 2 $rc "bad design spec exits 2"
grep -q "/design/variables/0/upper" "$work/err3.txt"; check "bad design spec names the path" $?

# -o that cannot be written is bad input, found before any work
: > "$work/a_file"
"$bin" analyze "$problems/flapping_blade.json" -o "$work/a_file/r.json" 2> "$work/err4.txt"; rc=$?
check_exit 2 $rc "-o under a file exits 2"
grep -q -- "-o $work/a_file/r.json" "$work/err4.txt"; check "-o problem is named" $?
"$bin" optimize "$problems/optimize_flapping_blade_closed_form.json" -o "$work/a_file" 2>/dev/null; rc=$?
check_exit 2 $rc "optimize -o an existing file exits 2"
# an infeasible design problem is not a success
printf '{"model": {"type": "flapping_blade", "parameters": {"lock_number": 6, "advance_ratio": 0}}, "floquet": {"azimuth_steps": 32},
 "design": {"variables": [{"name": "k_beta", "lower": -0.5, "upper": 0.5, "initial": 0}], "objective": {"mode": "flap"},
            "constraints": {"frequencies": [{"mode": "flap", "at_least": 1.5}]}}}' > "$work/infeasible.json"
"$bin" optimize "$work/infeasible.json" -o "$work/infeasible" > /dev/null; rc=$?
check_exit 1 $rc "an infeasible optimization exits 1"
grep -q '"feasible": false' "$work/infeasible/result.json"; check "its result says feasible: false" $?
# COBYLA with a fixed variable (lower = upper): NLopt refused its zero initial step, and the run
# failed ("zero step size", exit 1) with a history but no result.json
printf '{"model": {"type": "flapping_blade", "parameters": {"advance_ratio": 0}}, "floquet": {"azimuth_steps": 64},
 "design": {"variables": [{"name": "lock_number", "lower": 1, "upper": 16, "initial": 4, "scale": 1},
                          {"name": "k_beta", "lower": 0.21, "upper": 0.21, "initial": 0.21}],
            "objective": {"mode": "flap"}, "constraints": {"frequencies": [{"mode": "flap", "at_least": 0.9}]}},
 "optimizer": {"algorithm": "nlopt_cobyla", "max_evaluations": 200, "relative_tolerance": 1e-10}}' > "$work/cobyla_fixed.json"
"$bin" optimize "$work/cobyla_fixed.json" -o "$work/cobyla_fixed" > "$work/cobyla_fixed.txt" 2>&1; rc=$?
check_exit 0 $rc "COBYLA with a fixed variable exits 0"
grep -q "lock_number = 10.1192" "$work/cobyla_fixed.txt" && grep -q '"k_beta": 0.21' "$work/cobyla_fixed/result.json"
check "COBYLA with a fixed variable reaches gamma* = 16 sqrt(0.4), k_beta held" $?
# a decay margin of 0 on the hover rotor-body, whose free body's roots are zero (gradients of
# round-off): SLSQP "converged" back at its start, gamma = 5, where the objective still grows at
# 0.027 per unit; the KKT fit balanced that with multipliers of 6e14 on the free body's margins
# and it passed as an optimum, exit 0
printf '{"model": {"type": "rotor_body_hover"}, "design": {"variables": [{"name": "lock_number", "lower": 1, "upper": 10, "initial": 5}],
 "objective": {"maximize": "decay_rate", "mode": "rotor flap"}, "constraints": {"decay_margin": 0}},
 "optimizer": {"max_evaluations": 100, "relative_tolerance": 1e-10}}' > "$work/free_body.json"
"$bin" optimize "$work/free_body.json" -o "$work/free_body" > "$work/free_body.txt" 2>&1; rc=$?
check_exit 1 $rc "an optimum contradicted by round-off multipliers exits 1"
grep -q "not a first-order optimum" "$work/free_body.txt" && grep -q '"first_order_optimal": false' "$work/free_body/result.json"
check "the free body's round-off gradients take no multiplier" $?
# a mode the model does not have is bad input, named by its path
sed 's/"objective": {"mode": "flap"}/"objective": {"mode": "lag"}/' "$work/infeasible.json" > "$work/nomode.json"
"$bin" optimize "$work/nomode.json" -o "$work/nomode" > /dev/null 2> "$work/err5.txt"; rc=$?
check_exit 2 $rc "an unknown objective mode exits 2"
grep -q "/design/objective/mode" "$work/err5.txt"; check "the unknown mode is named by its path" $?

# sweep: a failing point is recorded and the study goes on; figures are made
printf '{"model": {"type": "constant_oscillators"}, "floquet": {"azimuth_steps": 8, "integrator": {"max_steps": 150}},
 "sweep": {"parameters": [{"name": "frequency_1", "values": [0.5, 0.6, 60, 0.7]}]}}' > "$work/sw_fail.json"
"$bin" sweep "$work/sw_fail.json" -o "$work/sw_fail" > "$work/sw_fail.txt" 2> "$work/sw_fail.err"; rc=$?
check "sweep with a failing point exits 0 (got $rc)" $rc
grep -q "point 2 failed: .*CV_TOO_MUCH_WORK" "$work/sw_fail.err"; check "the failing point is reported with its reason" $?
grep -q '^2,60,failed,.*CV_TOO_MUCH_WORK' "$work/sw_fail/points.csv"; check "the failing point is in points.csv" $?
[ "$(grep -c ',ok,' "$work/sw_fail/points.csv")" = 12 ]; check "the other points are in points.csv" $?
for f in root_locus.png modes_vs_frequency_1.png; do [ -s "$work/sw_fail/plots/$f" ]; check "sweep plotted $f" $?; done
# a string other than "all" for sensitivity.parameters: the message names both accepted forms
printf '{"model": {"type": "flapping_blade"}, "sensitivity": {"parameters": "ALL"}}' > "$work/params_all_caps.json"
"$bin" analyze "$work/params_all_caps.json" 2> "$work/err_all_caps.txt"; rc=$?
check_exit 2 $rc "sensitivity.parameters \"ALL\" exits 2"
grep -q '/sensitivity/parameters: found "ALL", expected an array of parameter names, or the string "all"' "$work/err_all_caps.txt"
check "the message names the array and \"all\"" $?
# plot of a study that did not finish (its journal, no sweep.json yet): the message says how to finish it
mkdir -p "$work/sw_unfinished" && cp "$work/sw_fail/points.jsonl" "$work/sw_fail/spec.json" "$work/sw_unfinished/"
"$bin" plot "$work/sw_unfinished" 2> "$work/err_unfinished.txt"; rc=$?
check_exit 2 $rc "plot of a study that did not finish exits 2"
grep -q -- "sweep --resume -o $work/sw_unfinished" "$work/err_unfinished.txt"; check "the message says how to finish the study" $?
# sweep --mode with a label the model never gives: bad input before a point runs (the study ran,
# then "no figures", exit 0)
"$bin" sweep "$work/sw_fail.json" -o "$work/sw_badmode" --mode lag > /dev/null 2> "$work/err6b.txt"; rc=$?
check_exit 2 $rc "sweep --mode with a label the model does not give exits 2"
grep -q -- "--mode lag: found a label the model constant_oscillators does not give, expected one of 'oscillator 1', 'oscillator 2'" "$work/err6b.txt" && [ ! -e "$work/sw_badmode" ]
check "the sweep's unknown mode is named before anything is written" $?
"$bin" plot "$work/sw_fail" --mode lagg -o "$work/sw_fail_plots" 2> "$work/err6.txt"; rc=$?
check_exit 2 $rc "plot --mode with a label no track has exits 2"
grep -q -- "--mode lagg" "$work/err6.txt"; check "the unknown plot mode is named" $?
"$bin" plot "$work/sw_fail" --optimum "$work/opt/result.json" -o "$work/sw_fail_plots" 2> "$work/err7.txt"; rc=$?
check_exit 2 $rc "plot --optimum on a one-parameter study exits 2"
# a method failing at points that are otherwise analysed is reported, not only left empty in points.csv
printf '{"model": {"type": "flapping_blade"}, "floquet": {"azimuth_steps": 8, "integrator": {"max_steps": 100}},
 "sensitivity": {"methods": ["adjoint", "chain_rule"]},
 "sweep": {"parameters": [{"name": "lock_number", "values": [0, 10]}]}}' > "$work/sw_method.json"
"$bin" sweep "$work/sw_method.json" -o "$work/sw_method" > /dev/null 2> "$work/sw_method.err"; rc=$?
check "a sweep whose chain rule fails exits 0 (got $rc)" $rc
[ "$(grep -c '^rotorsens: point [01]: chain_rule failed (its derivatives are empty there): .*CV_TOO_MUCH_WORK' "$work/sw_method.err")" = 2 ]
check "each point's chain-rule failure is reported with its reason" $?

# a decay rate constant over a two-parameter map (the flapping blade's pair: Re λ = −γ/16 by
# Liouville, whatever μ and k_β) still gives the contour map, on a grid and on scattered points
for design in '"parameters": [{"name": "advance_ratio", "values": [0.1, 0.2]}, {"name": "k_beta", "values": [0.0, 0.5]}]' \
              '"design": "points", "parameters": ["advance_ratio", "k_beta"], "points": [{"advance_ratio": 0.1, "k_beta": 0.0}, {"advance_ratio": 0.2, "k_beta": 2.0}, {"advance_ratio": 0.15, "k_beta": 0.5}]'; do
  rm -rf "$work/flat"
  printf '{"model": {"type": "flapping_blade", "parameters": {"lock_number": 8}}, "floquet": {"azimuth_steps": 32}, "sweep": {%s}}' "$design" > "$work/flat.json"
  "$bin" sweep "$work/flat.json" -o "$work/flat" > /dev/null 2> "$work/flat.err"; rc=$?
  check "a flat two-parameter sweep exits 0 (got $rc)" $rc
  ! grep -q "no figures" "$work/flat.err"; check "a flat decay rate is mapped" $?
  [ -s "$work/flat/plots/contour_flap_decay_rate.png" ]; check "the flat map is written" $?
  awk 'NF == 3 { if ($3 < 0.5 - 1e-9 || $3 > 0.5 + 1e-9) bad = 1; n++ } END { exit bad || n < 3 }' "$work/flat/plots/contour.dat"
  check "the mapped decay rate is γ/16 = 0.5" $?
  "$bin" plot "$work/flat" -o "$work/flat_plots" > /dev/null 2>&1; rc=$?
  check "plot of a flat map exits 0 (got $rc)" $rc
done
# a map through the flapping blade's lock at 1/2 per rev (γ = 6, μ = 0.3): where the pair has
# split into two real roots the map shows the least damped of them (the stability margin, as the
# optimizer measures it), whichever of them the mapped track holds
printf '{"model": {"type": "flapping_blade", "parameters": {"advance_ratio": 0.3}}, "floquet": {"azimuth_steps": 64},
 "sweep": {"parameters": [{"name": "k_beta", "from": -0.8, "to": -0.4, "count": 9}, {"name": "lock_number", "from": 4, "to": 8, "count": 5}]}}' > "$work/sw_lock_map.json"
"$bin" sweep "$work/sw_lock_map.json" -o "$work/sw_lock_map" --mode flap > /dev/null 2>&1; check "a map through a lock runs" $?
python3 -c "
import json
s = json.load(open('$work/sw_lock_map/sweep.json'))
pts = [json.loads(l) for l in open('$work/sw_lock_map/points.jsonl')]
rows = [l.split() for l in open('$work/sw_lock_map/plots/contour.dat') if l.strip()]
mapped = [t for t in s['tracks'] if t['label'] == 'flap'][0]
locked = hidden = 0
for i, r in enumerate(rows):
    margin = max(m['exponent'][0] for m in pts[i]['modes'] if m['real_multiplier']) if mapped['locked'][i] else mapped['exponent'][i][0]
    assert abs(float(r[2]) + margin) < 1e-9, (i, r, margin)
    locked += mapped['locked'][i]; hidden += mapped['locked'][i] and mapped['exponent'][i][0] < margin - 1e-6
assert locked >= 5 and hidden >= 1, (locked, hidden)
"; check "the map of a split pair shows its least damped root" $?
"$bin" sweep "$work/sw_fail.json" -o "$work/sw_fail" 2> "$work/sw_again.err"; rc=$?
check_exit 2 $rc "a second sweep into a study's directory exits 2"
grep -q -- "--resume" "$work/sw_fail.err" "$work/sw_again.err"; check "the message points to --resume" $?

# sweep: killed (SIGKILL) in the middle and resumed = uninterrupted, byte for byte
printf '{"model": {"type": "flap_lag_torsion_rotor"}, "floquet": {"azimuth_steps": 128},
 "sensitivity": {"parameters": ["precone"], "methods": ["adjoint"]},
 "sweep": {"threads": 2, "parameters": [{"name": "advance_ratio", "from": 0.0, "to": 0.5, "count": 8}]}}' > "$work/sw_rotor.json"
"$bin" sweep "$work/sw_rotor.json" -o "$work/sw_whole" > /dev/null 2>&1; check "rotor sweep runs" $?
"$bin" sweep "$work/sw_rotor.json" -o "$work/sw_killed" > /dev/null 2>&1 & pid=$!
sleep 1.5; kill -KILL $pid 2> /dev/null; wait $pid 2> /dev/null
"$bin" sweep --resume -o "$work/sw_killed" > "$work/sw_resume.txt" 2>&1; rc=$?
check "the killed sweep resumes (got $rc)" $rc
grep -q "resumed: [1-7] points" "$work/sw_resume.txt" || echo "note: the kill did not land mid-study: $(head -1 "$work/sw_resume.txt")"
for f in points.jsonl points.csv tracks.csv sweep.json; do
  cmp -s "$work/sw_whole/$f" "$work/sw_killed/$f"; check "resumed $f equals the uninterrupted one" $?
done
"$bin" sweep "$work/sw_rotor.json" -o "$work/sw_int" > /dev/null 2>&1 & pid=$!
sleep 1.5; kill -INT $pid 2> /dev/null; wait $pid; rc=$?
if [ $rc = 0 ]; then want=true; else want=false; fi
grep -q "\"complete\": $want" "$work/sw_int/sweep.json"
check "an interrupted sweep writes sweep.json marked incomplete (exit $rc)" $?

# sweep spec errors and plot of a two-parameter map with an optimum
printf '{"model": {"type": "flapping_blade"}, "sweep": {"parameters": [{"name": "lock_numbr", "values": [4]}]}}' > "$work/sw_bad.json"
"$bin" sweep "$work/sw_bad.json" -o "$work/sw_bad" 2> "$work/sw_bad.err"; rc=$?
check_exit 2 $rc "bad sweep spec exits 2"
grep -q '/sweep/parameters/0/name.*did you mean "lock_number"' "$work/sw_bad.err"; check "bad sweep parameter named with a did-you-mean" $?
[ ! -e "$work/sw_bad" ]; check "a bad sweep spec leaves no directory" $?
printf '{"model": {"type": "flapping_blade", "parameters": {"advance_ratio": 0.0}}, "floquet": {"azimuth_steps": 32},
 "sweep": {"parameters": [{"name": "lock_number", "from": 2, "to": 14, "count": 7}, {"name": "k_beta", "values": [0.2, 0.35, 0.5]}]}}' > "$work/sw_map.json"
"$bin" sweep "$work/sw_map.json" -o "$work/sw_map" --mode flap > /dev/null; check "two-parameter sweep runs" $?
[ -s "$work/sw_map/plots/contour_flap_decay_rate.png" ]; check "contour map plotted" $?
"$bin" plot "$work/sw_map/sweep.json" -o "$work/sw_map_plots" --optimum "$work/opt/result.json" --mode flap > /dev/null 2> "$work/plot.err"; rc=$?
check_exit 2 $rc "an optimum without the study's parameters exits 2"
grep -q "k_beta" "$work/plot.err"; check "the message names the missing parameter" $?
# the sweep's CSV cells are its JSON's numbers (points.csv those of points.jsonl, tracks.csv those of
# sweep.json's tracks), the same doubles read back: they were rounded to 12 digits (−0.375 for
# −0.3749999999998886), unlike analyze's per-mode table
python3 -c "
import csv, json
pts = {p['point']: p for p in map(json.loads, open('$work/sw_map/points.jsonl'))}
methods = json.load(open('$work/sw_map/spec.json')).get('sensitivity', {}).get('methods', ['adjoint'])
n = 0
for r in csv.DictReader(open('$work/sw_map/points.csv')):
  p = pts[int(r['point'])]; m = p['modes'][int(r['mode'])]
  for name, v in p['values'].items(): assert float(r[name]) == v, (r, name)
  pairs = [('exponent', m['exponent']), ('multiplier', m['multiplier'])]
  pairs += [('d_%s_%s' % (meth, par), z) for meth in methods for par, z in m['d_exponent'][meth].items()]
  for col, z in pairs:
    for part, x in zip(('_re', '_im'), z): assert float(r[col + part]) == x, (r['point'], col + part, r[col + part], x); n += 1
  assert float(r['decay_rate']) == m['decay_rate'] and float(r['frequency_per_rev']) == m['frequency_per_rev'], r
s = json.load(open('$work/sw_map/sweep.json'))
for r in csv.DictReader(open('$work/sw_map/tracks.csv')):
  z = s['tracks'][int(r['track'])]['exponent'][int(r['point'])]
  assert [float(r['exponent_re']), float(r['exponent_im'])] == z, (r, z); n += 1
assert n > 100, n
"; check "the sweep's CSV numbers are its JSON's, exactly" $?
# a --mode the model's modes never take is found before the study runs: it ran every point (a rotor
# study can take hours), then made no figures, exit 0
"$bin" sweep "$work/sw_map.json" -o "$work/sw_badmode" --mode lagg > /dev/null 2> "$work/sw_badmode.err"; rc=$?
check_exit 2 $rc "sweep --mode with a label the model does not have exits 2"
grep -q -- "--mode lagg: .*one of 'flap'" "$work/sw_badmode.err"; check "the sweep's unknown --mode is named with the model's labels" $?
[ ! -e "$work/sw_badmode" ]; check "a sweep with an unknown --mode leaves no directory" $?
# the Floquet analysis's notes at a point (the forward-flight rotor's caveat above mu = 0.55, which
# analyze writes in floquet.notes) are in the study's files and said on the console; they were lost
printf '{"model": {"type": "flap_lag_torsion_rotor"}, "floquet": {"azimuth_steps": 64},
 "sweep": {"threads": 1, "parameters": [{"name": "advance_ratio", "values": [0.3, 0.6]}]}}' > "$work/sw_caveat.json"
"$bin" sweep "$work/sw_caveat.json" -o "$work/sw_caveat" > /dev/null 2> "$work/sw_caveat.err"; rc=$?
check "a rotor sweep beyond mu = 0.55 runs (got $rc)" $rc
python3 -c "
import json, subprocess
pts = sorted(map(json.loads, open('$work/sw_caveat/points.jsonl')), key=lambda p: p['point'])
assert pts[0]['floquet_notes'] == [], pts[0]['floquet_notes']
spec = json.load(open('$work/sw_caveat.json')); spec.pop('sweep'); spec['model']['parameters'] = {'advance_ratio': 0.6}
json.dump(spec, open('$work/caveat_point.json', 'w'))
single = json.loads(subprocess.run(['$bin', 'analyze', '$work/caveat_point.json', '--json'], capture_output=True, text=True).stdout)
assert any('above 0.55' in n for n in single['floquet']['notes']), single['floquet']['notes']
assert pts[1]['floquet_notes'] == single['floquet']['notes'], (pts[1]['floquet_notes'], single['floquet']['notes'])
s = json.load(open('$work/sw_caveat/sweep.json'))
assert [(n['point'], n['note']) for n in s['floquet_notes']] == [(1, x) for x in single['floquet']['notes']], s['floquet_notes']
"; check "a point's Floquet notes are in points.jsonl and sweep.json, as analyze's floquet.notes" $?
grep -q "rotorsens: note: the Floquet analysis has notes at 1 point(s) .*; the first, at point 1: advance_ratio 0.6 is above 0.55" "$work/sw_caveat.err"
check "the sweep's console names the Floquet notes" $?
[ ! -e "$work/sw_map_plots" ]; check "a bad --optimum is found before any figure is written" $?
"$bin" plot "$work/blade.json" 2> /dev/null; rc=$?
check_exit 2 $rc "plot of a non-sweep result exits 2"

# optimize --resume: a run cut after two evaluations (and a torn line) ends at the same optimum
mkdir -p "$work/opt_cut"; cp "$work/opt/spec.json" "$work/opt_cut/"
head -2 "$work/opt/history.jsonl" > "$work/opt_cut/history.jsonl"; printf '{"evaluation": 3, "desi' >> "$work/opt_cut/history.jsonl"
"$bin" optimize --resume -o "$work/opt_cut" > "$work/opt_cut.txt"; rc=$?
check "optimize --resume exits 0 (got $rc)" $rc
[ "$(grep -c '(replayed)' "$work/opt_cut.txt")" = 2 ]; check "two evaluations replayed" $?
[ "$(grep -c . "$work/opt_cut/history.jsonl")" = "$(grep -c . "$work/opt/history.jsonl")" ]; check "resumed history has every evaluation once" $?
grep "^optimum" "$work/opt.txt" > "$work/opt_a"; grep "^optimum" "$work/opt_cut.txt" > "$work/opt_b"
cmp -s "$work/opt_a" "$work/opt_b"; check "resumed optimum equals the uninterrupted one" $?
printf '{"model": {"type": "flapping_blade"}}' > "$work/other.json"
"$bin" optimize "$work/other.json" --resume -o "$work/opt_cut" 2> "$work/opt_other.err"; rc=$?
check_exit 2 $rc "optimize --resume with another spec exits 2"

# a trim whose first blade integration fails: exit 1, written with nulls for what was never computed
printf '{"model": {"type": "flap_lag_torsion_rotor", "parameters": {"advance_ratio": 0.3, "thrust_coefficient": 0.005}},
 "trim": {"integrator": {"max_steps": 10}}}' > "$work/trim_fail.json"
for command in trim analyze; do
  "$bin" $command "$work/trim_fail.json" -o "$work/trim_fail_$command.json" > "$work/trim_fail.txt" 2>&1; rc=$?
  check_exit 1 $rc "$command: a trim failing in the integrator exits 1"
  python3 - "$work/trim_fail_$command.json" <<'PY'; check "$command: the failed trim has null controls, loads and residual, its reason and 0 iterations" $?
import json, sys
t = json.load(open(sys.argv[1]))["trim"]
assert t["converged"] is False and t["reason"].startswith("integrator failure") and t["iterations"] == 0, t
assert all(t["controls"][k] is None for k in ("collective", "cosine_cyclic", "sine_cyclic")), t["controls"]
assert all(v is None for v in t["rotor_loads"].values()) and t["residual_norm"] is None, t
PY
  grep -q "not computed" "$work/trim_fail.txt"; check "$command: the console says the controls were not computed" $?
done

# an integrator failure after a converged trim: exit 1, the trim kept in the result, the failure as data
printf '{"model": {"type": "flap_lag_torsion_rotor", "parameters": {"advance_ratio": 0.3, "thrust_coefficient": 0.005}},
 "floquet": {"integrator": {"max_steps": 10}}}' > "$work/floquet_fail.json"
"$bin" analyze "$work/floquet_fail.json" -o "$work/floquet_fail_result.json" > /dev/null 2> "$work/floquet_fail.err"; rc=$?
check_exit 1 $rc "a Floquet integrator failure after the trim exits 1"
python3 - "$work/floquet_fail_result.json" <<'PY'; check "its result keeps the converged trim and reports the failure" $?
import json, sys
d = json.load(open(sys.argv[1]))
assert d["trim"]["converged"] is True and d["trim"]["controls"]["collective"] > 0, d["trim"]
assert d["floquet"]["ok"] is False and "CV_TOO_MUCH_WORK" in d["floquet"]["error"], d["floquet"]
assert d["model"]["type"] == "flap_lag_torsion_rotor"
PY

# an -o where no file can be created is bad input, found before any work
for pair in analyze:forward_flight_rotor trim:forward_flight_rotor check-gradients:optimize_flapping_blade_closed_form; do
  command=${pair%%:*}
  "$bin" $command "$problems/${pair#*:}.json" -o /proc/rotorsens_x.json 2> "$work/err8.txt"; rc=$?
  check_exit 2 $rc "$command -o in an unwritable directory exits 2"
  grep -q -- "-o /proc/rotorsens_x.json: found '/proc', where no file can be created" "$work/err8.txt"; check "$command: the unwritable -o is named" $?
done
for pair in optimize:optimize_flapping_blade_closed_form sweep:sweep_advance_ratio; do
  command=${pair%%:*}
  "$bin" $command "$problems/${pair#*:}.json" -o /proc/rotorsens_dir 2> "$work/err9.txt"; rc=$?
  check_exit 2 $rc "$command -o under an unwritable directory exits 2"
  grep -q -- "-o /proc/rotorsens_dir: found '/proc'" "$work/err9.txt"; check "$command: the unwritable -o is named" $?
done
"$bin" plot "$work/sw_map" -o /proc/rotorsens_dir 2> "$work/err9.txt"; rc=$?
check_exit 2 $rc "plot -o under an unwritable directory exits 2"

# spec checks: a root cutout outboard of the tip loss; check_gradients steps; a design variable
# without initial; a non-string description; a sweep with no method
printf '{"model": {"type": "flap_lag_torsion_rotor", "parameters": {"tip_loss": 0.3, "root_cutout": 0.4, "hinge_offset": 0.1}}}' > "$work/cutout.json"
"$bin" trim "$work/cutout.json" 2> "$work/err10.txt"; rc=$?
check_exit 2 $rc "a root cutout outboard of the tip loss exits 2"
grep -q "/model/parameters/root_cutout: found 0.4, expected a root cutout < tip_loss" "$work/err10.txt"; check "the cutout is named by its path" $?
printf '{"model": {"type": "flapping_blade"}, "description": 5,
 "design": {"variables": [{"name": "lock_number", "lower": 1, "upper": 16}]}, "check_gradients": {"steps": [-1e-3, 0]}}' > "$work/badcheck.json"
"$bin" check-gradients "$work/badcheck.json" 2> "$work/err11.txt"; rc=$?
check_exit 2 $rc "bad check_gradients steps, a missing initial, a numeric description exit 2"
for path in /check_gradients/steps/0 /check_gradients/steps/1 /design/variables/0/initial /description; do
  grep -q "  $path: found" "$work/err11.txt"; check "$path is named" $?
done
[ "$(sort "$work/err11.txt" | uniq -d | wc -l)" = 0 ]; check "no problem is reported twice" $?
printf '{"model": {"type": "flapping_blade"}, "sensitivity": {"methods": []},
 "sweep": {"parameters": [{"name": "advance_ratio", "from": 0, "to": 0.5, "count": 3}]}}' > "$work/sw_nomethod.json"
"$bin" sweep "$work/sw_nomethod.json" -o "$work/sw_nomethod" 2> "$work/err12.txt"; rc=$?
check_exit 2 $rc "a sweep with an empty method list exits 2, as analyze does"
grep -q "/sensitivity/methods: found \[\]" "$work/err12.txt"; check "the empty method list is named" $?

# a zero derivative is checked against the finite differences' noise, not against itself
printf '{"model": {"type": "rotor_body_hover"}, "design": {"variables": [{"name": "nu_beta", "lower": 1.0, "upper": 1.3, "initial": 1.1},
 {"name": "lock_number", "lower": 3, "upper": 8, "initial": 5}], "objective": {"maximize": "decay_rate", "mode": "body roll"}}}' > "$work/cg_zero.json"
"$bin" check-gradients "$work/cg_zero.json" -o "$work/cg_zero_result.json" > "$work/cg_zero.txt"; rc=$?
check "check-gradients passes a derivative that is zero to round-off (got $rc)" $rc
python3 -c "
import json; d = json.load(open('$work/cg_zero_result.json'))
assert d['pass'] and all(abs(c['analytic']) < 1e-12 for c in d['checks']), d['checks']" ; check "its JSON says pass, with round-off derivatives" $?

# check-gradients where one step's design cannot be trimmed (beyond the largest trimmable thrust,
# C_T ~ 0.0168 here): that step is recorded with its failure, the others still check the gradient
# (they were all lost before: "run failed", no result)
printf '{"model": {"type": "flap_lag_torsion_rotor", "parameters": {"advance_ratio": 0.3, "hinge_sequence": "flap_lag_pitch"}},
 "floquet": {"azimuth_steps": 128},
 "design": {"variables": [{"name": "thrust_coefficient", "lower": 0.005, "upper": 0.0175, "initial": 0.0166}],
  "objective": {"maximize": "decay_rate", "mode": "lag"}},
 "check_gradients": {"steps": [5e-2, 1e-4, 1e-5]}}' > "$work/cg_trimfail.json"
"$bin" check-gradients "$work/cg_trimfail.json" -o "$work/cg_trimfail_result.json" > "$work/cg_trimfail.txt" 2> "$work/cg_trimfail.err"; rc=$?
check "check-gradients with a step beyond the trimmable thrust still checks the gradient (got $rc)" $rc
grep -q "finite-difference step 0.05 of thrust_coefficient left out: .*trim did not converge" "$work/cg_trimfail.err"
check "the left-out step is reported with its reason" $?
python3 -c "
import json; d = json.load(open('$work/cg_trimfail_result.json'))
c = d['checks'][0]; s = c['sweep']
assert s[0]['finite_difference'] is None and 'trim did not converge' in s[0]['failure'], s[0]
assert all(isinstance(x['finite_difference'], float) for x in s[1:]), s
# the adjoint derivative against the central differences of the trimmed designs (a second method)
assert abs(c['best_finite_difference'] - c['analytic']) <= 1e-5 * abs(c['analytic']), c
assert d['pass'], d" ; check "its JSON records the failed step and the others agree with the adjoint gradient" $?

# check-gradients of finite-difference gradients where the chain rule is refused (chord 0.3 at
# mu 0.3: a pitch root's eigenvector range 1.9e13, docs/models.md N-8): the finite-difference
# gradient is still checked against the step sweep and written, the chain rule null with its
# refusal; exit 1 (before: exit 1, the computed gradient lost, no result)
printf '{"model": {"type": "flap_lag_torsion_rotor", "parameters": {"advance_ratio": 0.3, "thrust_coefficient": 0.005, "chord": 0.3}},
 "floquet": {"azimuth_steps": 128},
 "design": {"variables": [{"name": "precone", "lower": -0.03, "upper": 0.05, "initial": 0.0}],
  "objective": {"maximize": "decay_rate", "mode": "lag"}},
 "optimizer": {"gradient": "finite_difference"},
 "check_gradients": {"steps": [1e-3, 1e-4]}}' > "$work/cg_ill.json"
"$bin" check-gradients "$work/cg_ill.json" -o "$work/cg_ill_result.json" > "$work/cg_ill.txt" 2> "$work/cg_ill.err"; rc=$?
check_exit 1 $rc "check-gradients where the chain rule is refused exits 1"
grep -q "chain rule cannot be evaluated at the initial design.*eigenvector range of mode" "$work/cg_ill.err"
check "the refused chain rule is named on stderr" $?
python3 -c "
import json; d = json.load(open('$work/cg_ill_result.json'))
assert 'eigenvector range' in d['chain_rule_failure'] and d['pass'] is False, d
c = d['checks'][0]; assert c['chain_rule'] is None and c['relative_error_chain_rule'] is None, c
# the finite-difference gradient against the check's own central differences (other steps)
assert abs(c['best_finite_difference'] - c['analytic']) <= 1e-4 * abs(c['analytic']), c" ; check "its JSON keeps the finite-difference check and the chain rule's refusal" $?

# check-gradients near a design variable's bounds: the steps stay within them (from Lock number
# 0.01 in [0.01, 16], scale 16, the central step 1e-2 evaluated gamma = -0.15), one-sided of second
# order towards the side with room, h halved where x +- 2h does not fit; the scheme is written
printf '{"model": {"type": "flapping_blade", "parameters": {"k_beta": 0.21, "advance_ratio": 0.0}}, "floquet": {"azimuth_steps": 64},
 "design": {"variables": [{"name": "lock_number", "lower": 0.01, "upper": 16, "initial": 0.01},
  {"name": "k_beta", "lower": 0.2, "upper": 0.22, "initial": 0.215, "scale": 1}], "objective": {"maximize": "decay_rate", "mode": "flap"}},
 "check_gradients": {"steps": [1e-2, 1e-3, 1e-4]}}' > "$work/cg_bound.json"
"$bin" check-gradients "$work/cg_bound.json" -o "$work/cg_bound_result.json" > "$work/cg_bound.txt"; rc=$?
check "check-gradients at a bound passes (got $rc)" $rc
python3 -c "
import json; d = json.load(open('$work/cg_bound_result.json'))
lo = {'lock_number': 0.01, 'k_beta': 0.2}; hi = {'lock_number': 16.0, 'k_beta': 0.22}; x = {'lock_number': 0.01, 'k_beta': 0.215}
expected = {'lock_number': ['forward'] * 3, 'k_beta': ['backward', 'central', 'central']}
for c in d['checks']:
  v = c['variable']
  assert [s['scheme'] for s in c['sweep']] == expected[v], (v, c['sweep'])
  for s in c['sweep']:
    h = s['step']
    reach = {'central': (x[v] - h, x[v] + h), 'forward': (x[v], x[v] + 2 * h), 'backward': (x[v] - 2 * h, x[v])}[s['scheme']]
    assert lo[v] <= reach[0] + 1e-15 and reach[1] <= hi[v] + 1e-15, (v, s)
  # the hovering blade's decay rate is gamma/16 (closed form): derivatives 1/16 and 0
  exact = 1 / 16 if v == 'lock_number' else 0.0
  assert all(abs(s['finite_difference'] - exact) < 1e-6 for s in c['sweep']), c
assert [s['scheme'] for s in d['schemes'][1]['steps']] == expected['k_beta'], d['schemes']
assert d['pass'], d" ; check "its steps stay within the bounds, one-sided there, and give the closed form" $?
grep -q "lock_number = 0.01 lies within a step of its bounds" "$work/cg_bound.txt"; check "the console names the one-sided variable" $?

# A trim tolerance below what the trim's integration resolves (rtol 1e-6 against the default
# 1e-10): the line search fails on the integration's noise, and the message says that is why
# (it said only "line search failed").
printf '{"model": {"type": "flap_lag_torsion_rotor", "parameters": {"advance_ratio": 0.5}}, "trim": {"integrator": {"relative_tolerance": 1e-6}}}' > "$work/loose_trim.json"
"$bin" trim "$work/loose_trim.json" -o "$work/loose_trim_out.json" > /dev/null 2> "$work/loose_trim.err"; rc=$?
[ $rc -eq 1 ] && grep -q "trim.tolerance 1e-10 is below what it resolves" "$work/loose_trim.err"
check "a trim tolerance below the integration's resolution fails (exit 1, got $rc) saying so" $?

# check-gradients with a fixed variable (lower = upper, allowed): no step fits within its bounds,
# so it is checked against the chain rule alone; it failed every check (nan inf FAIL), exit 1.
# The hovering blade's decay rate is gamma/16: d/dk_beta = 0 and d/dlock_number = 1/16.
printf '{"model": {"type": "flapping_blade", "parameters": {"k_beta": 0.21, "advance_ratio": 0.0}}, "floquet": {"azimuth_steps": 64},
 "design": {"variables": [{"name": "lock_number", "lower": 1, "upper": 16, "initial": 4},
  {"name": "k_beta", "lower": 0.21, "upper": 0.21, "initial": 0.21}], "objective": {"maximize": "decay_rate", "mode": "flap"}}}' > "$work/cg_fixed.json"
"$bin" check-gradients "$work/cg_fixed.json" -o "$work/cg_fixed_result.json" > "$work/cg_fixed.txt" 2> "$work/cg_fixed.err"; rc=$?
check "check-gradients with a fixed variable passes (got $rc)" $rc
python3 -c "
import json; d = json.load(open('$work/cg_fixed_result.json'))
rows = {c['variable']: c for c in d['checks']}
assert rows['k_beta'].get('fixed') is True and rows['k_beta']['best_finite_difference'] is None, rows['k_beta']
assert abs(rows['k_beta']['analytic']) < 1e-9 and rows['k_beta']['relative_error_chain_rule'] < 1e-6, rows['k_beta']
assert rows['k_beta']['sweep'] == [] and [s['steps'] for s in d['schemes'] if s['variable'] == 'k_beta'] == [[]], (rows['k_beta'], d['schemes'])
assert len(rows['lock_number']['sweep']) == len(d['schemes'][0]['steps']) > 0, rows['lock_number']
assert 'fixed' not in rows['lock_number'] and abs(rows['lock_number']['best_finite_difference'] - 1 / 16) < 1e-7, rows['lock_number']
assert d['pass'], d" ; check "the fixed variable is checked against the chain rule alone, the other by differences" $?
grep -q "k_beta is fixed (lower = upper = 0.21)" "$work/cg_fixed.txt"; check "the console says the fixed variable is checked by the chain rule alone" $?
# A fixed variable's scale (max(|initial|, 1)) is no design range: its entry must not set the size
# the other variables' errors are relative to. The flap frequency's dk_beta (0.47 × 1) outweighed
# dlock_number × 15 (0.22), and every error of lock_number was reported 2.1 times too small.
printf '{"model": {"type": "flapping_blade", "parameters": {"k_beta": 0.21, "advance_ratio": 0.0}}, "floquet": {"azimuth_steps": 64},
 "design": {"variables": [{"name": "lock_number", "lower": 1, "upper": 16, "initial": 4},
  {"name": "k_beta", "lower": 0.21, "upper": 0.21, "initial": 0.21}], "objective": {"maximize": "decay_rate", "mode": "flap"},
  "constraints": {"frequencies": [{"mode": "flap", "at_least": 0.9}]}}}' > "$work/cg_fixed2.json"
"$bin" check-gradients "$work/cg_fixed2.json" -o "$work/cg_fixed2_result.json" > /dev/null 2>&1; rc=$?
check "check-gradients with a fixed variable and a frequency constraint passes (got $rc)" $rc
python3 -c "
import json, math; d = json.load(open('$work/cg_fixed2_result.json'))
rows = {(c['function'], c['variable']): c for c in d['checks']}
f = [k for k in rows if k[0].startswith('frequency')][0][0]
lock, beta = rows[(f, 'lock_number')], rows[(f, 'k_beta')]
# closed form: frequency sqrt(1 + k_beta - (gamma/16)^2): d/dgamma = -gamma/256/nu, d/dk_beta = 1/(2 nu)
nu = math.sqrt(1.21 - (4 / 16) ** 2)
assert abs(lock['analytic'] + 4 / 256 / nu) < 1e-8 and abs(beta['analytic'] - 0.5 / nu) < 1e-8, (lock, beta)
size = abs(lock['analytic']) * 15  # the range of lock_number: its scale
for s in lock['sweep']:
  assert abs(s['relative_error'] - abs(s['finite_difference'] - lock['analytic']) * 15 / size) <= 1e-9 * s['relative_error'] + 1e-15, (s, size)
assert abs(beta['relative_error_chain_rule'] - abs(beta['chain_rule'] - beta['analytic']) / max(size, abs(beta['analytic']))) < 1e-15, beta
" ; check "the errors of a free variable are relative to the free variables' gradient, not to a fixed one's entry" $?

# check-gradients of the trimmed rotor with a loose trim.tolerance (1e-3, the spec allows it): the
# differenced designs are trimmed tighter, so their differences are those of the rotor trimmed to
# 1e-10 (a warm-started trim met 1e-3 without a Newton step: an untrimmed rotor's differences), and
# the noise floor is that of the tight trims (at 1e-3 / step every check passed)
for tol in 1e-3 1e-10; do
printf '{"model": {"type": "flap_lag_torsion_rotor", "parameters": {"advance_ratio": 0.3, "thrust_coefficient": 0.005, "hinge_sequence": "flap_lag_pitch"}},
 "trim": {"tolerance": %s}, "floquet": {"azimuth_steps": 128},
 "design": {"variables": [{"name": "precone", "lower": -0.03, "upper": 0.05, "initial": 0.0}],
  "objective": {"maximize": "decay_rate", "mode": "lag"}},
 "check_gradients": {"steps": [1e-3, 1e-4]}}' $tol > "$work/cg_trim_$tol.json"
"$bin" check-gradients "$work/cg_trim_$tol.json" -o "$work/cg_trim_${tol}_result.json" > "$work/cg_trim_$tol.txt" 2>&1
done
python3 -c "
import json
loose = json.load(open('$work/cg_trim_1e-3_result.json'))['checks']
tight = json.load(open('$work/cg_trim_1e-10_result.json'))['checks']
for a, b in zip(loose, tight):
  assert a['function'] == b['function'], (a, b)
  for s in a['sweep']:  # every step's difference is the tightly trimmed rotor's derivative
    assert abs(s['finite_difference'] - b['analytic']) <= 1e-5 * abs(b['analytic']) + 1e-9, (a['function'], s, b['analytic'])
" ; check "check-gradients through a loose trim differences the trimmed rotor" $?

# the damping ratio of the free body's zero root (-7e-17) is undefined: the initial design fails
# with the reason, exit 1 (it measured 1 and "converged"); with nothing to plot, no empty
# convergence.png and no "gnuplot not available"
printf '{"model": {"type": "rotor_body_hover"}, "floquet": {"azimuth_steps": 64},
 "design": {"variables": [{"name": "nu_beta", "lower": 1.0, "upper": 1.3, "initial": 1.2}],
            "objective": {"maximize": "damping_ratio", "mode": "body roll"}}}' > "$work/ratio0.json"
"$bin" optimize "$work/ratio0.json" -o "$work/ratio0" > "$work/ratio0.txt" 2> "$work/ratio0.err"; rc=$?
check_exit 1 $rc "optimizing the damping ratio of a zero root exits 1"
grep -q "the damping ratio of the 'body roll' mode is undefined" "$work/ratio0.txt"; check "its message says why" $?
! grep -q "gnuplot not available" "$work/ratio0.err"; check "no design to plot is not 'gnuplot not available'" $?
[ ! -e "$work/ratio0/convergence.png" ]; check "no design to plot leaves no empty convergence.png" $?

# optimize with the (default) adjoint gradient there: the initial design fails with the refusal and
# the way through (finite-difference gradients), exit 1
sed 's/"gradient": "finite_difference"/"gradient": "adjoint"/' "$work/cg_ill.json" > "$work/opt_ill.json"
"$bin" optimize "$work/opt_ill.json" -o "$work/opt_ill" > "$work/opt_ill.txt" 2>&1; rc=$?
check_exit 1 $rc "optimize where the adjoint is refused exits 1"
python3 -c "
import json; d = json.load(open('$work/opt_ill/result.json')); o = d['optimizer']
assert o['status'] == 'initial_point_failed' and 'eigenvector range' in o['message'] and '\"gradient\": \"finite_difference\"' in o['message'], o" ; check "its message names the refusal and the finite-difference gradient" $?

# ... and its history line keeps what the analysis computed (it was "conditions": [] and objective
# null): the objective, the condition's measure, exponents and labels, the gradient null; the same
# numbers as analyze of that design (a separate run: cold trim, its own Floquet analysis)
printf '{"model": {"type": "flap_lag_torsion_rotor", "parameters": {"advance_ratio": 0.3, "thrust_coefficient": 0.005, "chord": 0.3, "precone": 0.0}},
 "floquet": {"azimuth_steps": 128}}' > "$work/an_ill.json"
"$bin" analyze "$work/an_ill.json" --json > "$work/an_ill_result.json" 2> /dev/null; rc=$?
check "analyze at the ill-conditioned design without derivatives exits 0 (got $rc)" $rc
python3 -c "
import json; a = json.load(open('$work/an_ill_result.json'))
h = json.loads(open('$work/opt_ill/history.jsonl').readline())
assert h['ok'] is False and 'eigenvector range' in h['failure'], h
c = h['conditions'][0]
assert len(c['exponents']) == len(a['modes']) and c['labels'] == [m['label'] for m in a['modes']], c
for e, m in zip(c['exponents'], a['modes']):
  assert abs(e[0] - m['exponent'][0]) <= 1e-9 and abs(e[1] - m['exponent'][1]) <= 1e-9, (e, m['exponent'])
lag = [-m['exponent'][0] for m in a['modes'] if m['label'] == 'lag']
assert h['objective'] == c['measure'] and min(abs(h['objective'] - x) for x in lag) <= 1e-9, (h['objective'], lag)
assert c['gradient'] == [None] and h['gradient_norm'] is None, c" ; check "the refused design's history line keeps its objective, exponents and labels" $?
# the console's N-8 warning says what happened to the derivatives: none were requested here
"$bin" analyze "$work/an_ill.json" > "$work/an_ill.txt" 2>&1
grep -q "warning: mode .* eigenvector range .*no derivatives were requested" "$work/an_ill.txt"; check "the N-8 warning says no derivatives were requested" $?
! grep -q "are refused" "$work/an_ill.txt"; check "the N-8 warning does not claim a refusal that did not happen" $?
sed 's/"floquet"/"sensitivity": {"parameters": ["precone"], "methods": ["adjoint", "finite_difference"]}, "floquet"/' "$work/an_ill.json" > "$work/an_ill_d.json"
"$bin" analyze "$work/an_ill_d.json" > "$work/an_ill_d.txt" 2>&1; rc=$?
check_exit 1 $rc "analyze at the ill-conditioned design with adjoint derivatives exits 1"
grep -q "warning: mode .*finite_difference derivatives are written null; adjoint derivatives are refused for every mode" "$work/an_ill_d.txt"
check "with derivatives requested the N-8 warning names the refused and the nulled ones" $?

# sweep points carry the methods' notes and each mode's N-8 numbers, as analyze: the hover blade at
# lock_number 16 (k_beta 0) is critically damped, its derivatives null with a note on the defective root
printf '{"model": {"type": "flapping_blade", "parameters": {"k_beta": 0.0, "advance_ratio": 0.0}}, "floquet": {"azimuth_steps": 128},
 "sweep": {"parameters": [{"name": "lock_number", "values": [12, 16]}]}}' > "$work/sw_notes.json"
"$bin" sweep "$work/sw_notes.json" -o "$work/sw_notes" > /dev/null 2>&1; rc=$?
check "a sweep through a defective root exits 0 (got $rc)" $rc
python3 -c "
import json; p = [json.loads(l) for l in open('$work/sw_notes/points.jsonl')]
assert p[0]['methods']['adjoint']['notes'] == [], p[0]['methods']
assert p[1]['modes'][0]['d_exponent']['adjoint']['lock_number'][0] is None
assert any('defective' in n for n in p[1]['methods']['adjoint']['notes']), p[1]['methods']
for m in p[0]['modes']: assert abs(m['eigenvector_range'] - 1) <= 1e-8 and m['periodic_condition_number'] >= 1, m
assert all('eigenvector_range' in m and 'periodic_condition_number' in m for m in p[1]['modes']), p[1]['modes']
s = json.load(open('$work/sw_notes/sweep.json'))
assert [n['point'] for n in s['notes']] == [1] * len(p[1]['methods']['adjoint']['notes']) and s['notes'][0]['method'] == 'adjoint', s['notes']
assert all(len(t['eigenvector_range']) == 2 for t in s['tracks']), s['tracks']" ; check "sweep points and sweep.json carry the notes and the per-mode N-8 numbers" $?

# an optimizer 'converged' at a design its KKT check says is not optimal is not a success
printf '{"model": {"type": "flapping_blade", "parameters": {"k_beta": 0.21, "advance_ratio": 0.0}}, "floquet": {"azimuth_steps": 64},
 "design": {"variables": [{"name": "lock_number", "lower": 1, "upper": 16, "initial": 4}, {"name": "k_beta", "lower": 0, "upper": 1, "initial": 0.21},
  {"name": "advance_ratio", "lower": 0, "upper": 0.5, "initial": 0.1}], "objective": {"maximize": "decay_rate", "mode": "flap"},
  "constraints": {"frequencies": [{"mode": "flap", "at_least": 0.9}]}},
 "optimizer": {"algorithm": "nlopt_slsqp", "max_evaluations": 40, "relative_tolerance": 1e-10}}' > "$work/opt_stall.json"
"$bin" optimize "$work/opt_stall.json" -o "$work/opt_stall" > "$work/opt_stall.txt"; rc=$?
check_exit 1 $rc "a stalled optimization that is not first-order optimal exits 1"
python3 -c "
import json; d = json.load(open('$work/opt_stall/result.json'))
o = d['optimizer']; assert o['success'] is False and 'not a first-order optimum' in o['message'], o
assert d['optimality']['first_order_optimal'] is False" ; check "its result says success false, with the reason" $?
grep -q "NOT converged" "$work/opt_stall.txt"; check "the console says NOT converged" $?

# -o as the README writes it: a relative directory with a trailing slash ("run/"), or one whose
# parent is missing too ("new/sub"), is created, not refused as unwritable (exit 2 before)
mkdir -p "$work/cwd"
(cd "$work/cwd" && "$bin" optimize "$problems/optimize_flapping_blade_closed_form.json" -o run/ > /dev/null 2> "$work/err_slash.txt"); rc=$?
why=$(head -c 200 "$work/err_slash.txt")
[ $rc = 0 ]; check "optimize -o run/ (relative, trailing slash, missing) exits 0 (got $rc: $why)" $?
[ -s "$work/cwd/run/result.json" ]; check "optimize -o run/ wrote run/result.json" $?
(cd "$work/cwd" && "$bin" optimize --resume -o run/ > /dev/null 2>&1); rc=$?
[ $rc = 0 ]; check "optimize --resume -o run/ exits 0 (got $rc)" $?
printf '{"model": {"type": "flapping_blade"}, "floquet": {"azimuth_steps": 16},
 "sweep": {"parameters": [{"name": "advance_ratio", "values": [0.1, 0.2]}]}}' > "$work/cwd/tiny_sweep.json"
(cd "$work/cwd" && "$bin" sweep tiny_sweep.json -o new/sub > /dev/null 2> "$work/err_nested.txt"); rc=$?
why=$(head -c 200 "$work/err_nested.txt")
[ $rc = 0 ]; check "sweep -o new/sub (relative, parent missing) exits 0 (got $rc: $why)" $?
[ -s "$work/cwd/new/sub/sweep.json" ]; check "sweep -o new/sub wrote new/sub/sweep.json" $?

# a frequency-locked pair (undamped oscillators at 0.5 and 1.5 per rev share the multiplier -1): a
# time-invariant system's modes are A's eigenvectors, whose derivatives the adjoint gives
# (docs/models.md N-9); finite differences' are {"unavailable": reason} (their differences of
# eigenvectors either side of a split multiplier were written as numbers ~1e5)
printf '{"model": {"type": "constant_oscillators", "parameters": {"frequency_1": 0.5, "frequency_2": 1.5, "damping_1": 0, "damping_2": 0}},
 "floquet": {"azimuth_steps": 16}, "sensitivity": {"parameters": ["coupling"], "methods": ["adjoint", "finite_difference"], "eigenvectors": true}}' > "$work/locked.json"
"$bin" analyze "$work/locked.json" -o "$work/locked_result.json" > /dev/null; rc=$?
check "a locked system's analysis exits 0 (got $rc)" $rc
python3 -c "
import json; d = json.load(open('$work/locked_result.json'))
assert len(d['floquet']['locked_pairs']) == 6, d['floquet']['locked_pairs']
for m in d['modes']:
    assert 'congruent modulo i with mode' in m['d_eigenvector']['finite_difference']['unavailable'], m['index']
    assert 'unavailable' not in m['d_eigenvector']['adjoint'], m['index']" ; check "a congruent time-invariant mode's d_eigenvector: the adjoint's, unavailable by finite differences" $?

# equation_28 forced on the rotating hover: the six cyclic modes have ∫uᵀu ≈ 0 (Σ e^{2iψ_m} = 0 over
# the blades), and dividing by it wrote max|u| ~ 4e6 and d_eigenvector ~ 1e10 silently; they are
# normalized Hermitian (∫uᴴu = 1: |u| ≤ ~1) with a note naming each, on the console too
printf '{"model": {"type": "rotor_body_hover"}, "floquet": {"normalization": "equation_28", "azimuth_steps": 32},
 "sensitivity": {"parameters": ["lock_number"], "methods": ["adjoint"], "eigenvectors": true}, "output": {"eigenvectors": true}}' > "$work/eq28.json"
"$bin" analyze "$work/eq28.json" -o "$work/eq28_result.json" > "$work/eq28_out.txt"; rc=$?
check "forced equation_28 on the rotating hover exits 0 (got $rc)" $rc
python3 -c "
import json; d = json.load(open('$work/eq28_result.json'))
notes = d['floquet']['notes']
hermitian = [m['index'] for m in d['modes'] if m['normalization'] == 'hermitian']
assert len(hermitian) == 6, hermitian
assert len(notes) == 6 and all(any(n.startswith('mode %d (' % k) for n in notes) for k in hermitian), notes
for m in d['modes']:
    assert max(abs(complex(*z)) for u in m['eigenvector'] for z in u) < 1, m['index']
    if 'unavailable' not in m['d_eigenvector']['adjoint']:
        assert max(abs(complex(*z)) for u in m['d_eigenvector']['adjoint']['lock_number'] for z in u) < 10, m['index']
"; check "forced equation_28: degenerate modes Hermitian with a note each, |u| and |du| bounded" $?
[ "$(grep -c 'note: mode .*Eq. 28 is degenerate' "$work/eq28_out.txt")" = 6 ]; check "forced equation_28: the console prints the six notes" $?

# an option the command does not take is bad input, not silently ignored
"$bin" optimize "$problems/optimize_flapping_blade_closed_form.json" --json -o "$work/opt_json" > /dev/null 2> "$work/err_opt.txt"; rc=$?
check_exit 2 $rc "optimize --json exits 2"
grep -q -- "'optimize' takes no --json option" "$work/err_opt.txt"; check "the inapplicable option is named" $?
[ ! -e "$work/opt_json" ]; check "nothing is written for an inapplicable option" $?
"$bin" analyze "$problems/flapping_blade.json" --threads 2 > /dev/null 2>&1; rc=$?
check_exit 2 $rc "analyze --threads exits 2"
# --threads 0 means all cores, as sweep.threads 0 does; a negative count is bad input
"$bin" sweep "$work/sw_notes.json" -o "$work/sw_threads0" --threads 0 > /dev/null 2>&1; rc=$?
check "sweep --threads 0 (all cores) runs (got $rc)" $rc
[ -s "$work/sw_threads0/sweep.json" ]; check "sweep --threads 0 writes its study" $?
"$bin" sweep "$work/sw_notes.json" -o "$work/sw_threads_neg" --threads -1 > /dev/null 2> "$work/err_threads.txt"; rc=$?
[ $rc = 2 ] && grep -q -- "--threads needs a whole number from 0" "$work/err_threads.txt"; check "sweep --threads -1 exits 2 naming the option (got $rc)" $?

# --resume without a spec reads DIR/spec.json: a message about it names that file, not "default spec"
cp "$work/opt_stall/history.jsonl" "$work/cwd/run/history.jsonl"  # three design variables, not one
(cd "$work/cwd" && "$bin" optimize --resume -o run/ > /dev/null 2> "$work/err_label.txt"); rc=$?
check_exit 2 $rc "resume with another run's history exits 2"
grep -q "^rotorsens: run/spec.json: " "$work/err_label.txt"; check "the message names run/spec.json" $?

# the default problem's free-body roots are zero to the integration's accuracy (1.4e-16 or 0):
# their damping ratio is null (it was -1.0, +1.0 or null by the sign of round-off), every other
# mode's is -Re/|lambda|; and RESULT.modes.csv beside the JSON holds the same numbers, exactly
"$bin" analyze -o "$work/default.json" > /dev/null; rc=$?
check "the default analyze runs (got $rc)" $rc
python3 - "$work/default.json" <<'PY'; check "zero roots have a null damping ratio, the others -Re/|lambda|" $?
import json, sys
d = json.load(open(sys.argv[1]))
nulls = 0
for m in d["modes"]:
    z = complex(*m["exponent"])
    if abs(z) < 1e-10:
        nulls += 1
        assert m["damping_ratio"] is None and m["label"].startswith("body"), m
    else:
        assert abs(m["damping_ratio"] + z.real / abs(z)) <= 1e-15 * abs(z.real / abs(z)), m
assert nulls == 2, nulls
PY
[ -s "$work/default.modes.csv" ]; check "analyze -o default.json writes default.modes.csv" $?
python3 - "$work/default.json" "$work/default.modes.csv" <<'PY'; check "the modes CSV's numbers equal the JSON's" $?
import csv, json, sys
d = json.load(open(sys.argv[1]))
rows = list(csv.DictReader(open(sys.argv[2])))
methods = ["adjoint", "chain_rule", "finite_difference"]  # the default spec's order
params = d["sensitivity"]["parameters"]
header = ["index", "label", "exponent_re", "exponent_im", "multiplier_re", "multiplier_im", "decay_rate",
          "frequency_per_rev", "damping_ratio"] + [f"d_{m}_{p}_{c}" for m in methods for p in params for c in ("re", "im")]
assert list(rows[0].keys()) == header, list(rows[0].keys())
assert len(rows) == len(d["modes"]) == 10
cell = lambda x: "" if x is None else x
for r, m in zip(rows, d["modes"]):
    assert int(r["index"]) == m["index"] and r["label"] == m["label"]
    pairs = [("exponent_re", m["exponent"][0]), ("exponent_im", m["exponent"][1]),
             ("multiplier_re", m["multiplier"][0]), ("multiplier_im", m["multiplier"][1]),
             ("decay_rate", m["decay_rate"]), ("frequency_per_rev", m["frequency_per_rev"]),
             ("damping_ratio", m["damping_ratio"])]
    for meth in methods:
        for p in params:
            pairs += [(f"d_{meth}_{p}_re", m["d_exponent"][meth][p][0]), (f"d_{meth}_{p}_im", m["d_exponent"][meth][p][1])]
    for key, value in pairs:
        if value is None:
            assert r[key] == "", (key, r[key])
        else:
            assert float(r[key]) == value, (m["index"], key, r[key], value)
PY

# a trim that fails (C_T = 0.05 does not trim): the result still names the model and its parameters;
# no modes table, and one left by an earlier run is removed
printf '{"model": {"type": "flap_lag_torsion_rotor", "parameters": {"thrust_coefficient": 0.05}}}' > "$work/ct.json"
: > "$work/ct_result.modes.csv"
for command in analyze trim; do
  "$bin" $command "$work/ct.json" -o "$work/ct_result.json" > /dev/null 2>&1; rc=$?
  check_exit 1 $rc "$command: a trim that fails exits 1"
  python3 -c "
import json; d = json.load(open('$work/ct_result.json'))
assert d['rotorsens']['command'] == '$command', d['rotorsens']
assert d['model']['type'] == 'flap_lag_torsion_rotor' and d['model']['parameters']['thrust_coefficient'] == 0.05, d.get('model')
assert d['model']['hinge_sequence'] == 'flap_pitch_lag' and len(d['model']['states']) == 6, d['model']
assert d['trim']['converged'] is False" ; check "$command: the failed trim's result names the model and its parameters" $?
done
[ ! -e "$work/ct_result.modes.csv" ]; check "a failed analyze leaves no modes table" $?

# eigenvector derivatives by the chain rule alone: it gives none, so the spec is bad input
printf '{"model": {"type": "flapping_blade"}, "sensitivity": {"parameters": ["lock_number"], "methods": ["chain_rule"], "eigenvectors": true}}' > "$work/cr_ev.json"
"$bin" analyze "$work/cr_ev.json" -o "$work/cr_ev_result.json" 2> "$work/err_cr_ev.txt"; rc=$?
check_exit 2 $rc "chain_rule with eigenvectors exits 2"
grep -q "/sensitivity/eigenvectors: .*the chain rule gives no eigenvector derivatives" "$work/err_cr_ev.txt"; check "the message names the path and why" $?
[ ! -e "$work/cr_ev_result.json" ]; check "no result for chain_rule with eigenvectors" $?

# the trimmed blade's number_of_blades has no effect at a given solidity: a derivative or a sweep
# over it says so in a note (analyze's console and result, the sweep's points and summary)
printf '{"model": {"type": "flap_lag_torsion_rotor", "parameters": {"advance_ratio": 0.04}},
 "sensitivity": {"parameters": ["number_of_blades"], "methods": ["adjoint"]}}' > "$work/blades.json"
"$bin" analyze "$work/blades.json" -o "$work/blades_result.json" > "$work/blades.txt"; rc=$?
check "analyze by number_of_blades runs (got $rc)" $rc
grep -q "note: number_of_blades has no effect on the flap_lag_torsion_rotor model" "$work/blades.txt"; check "the console notes that the blade count has no effect" $?
python3 -c "
import json; d = json.load(open('$work/blades_result.json'))
assert any(n.startswith('number_of_blades has no effect') for n in d['sensitivity']['methods']['adjoint']['notes'])
assert all(abs(complex(*m['d_exponent']['adjoint']['number_of_blades'])) < 1e-8 for m in d['modes'])" ; check "the result notes it beside zero derivatives" $?
printf '{"model": {"type": "flap_lag_torsion_rotor", "parameters": {"advance_ratio": 0.04}},
 "sweep": {"parameters": [{"name": "number_of_blades", "values": [2, 4]}], "threads": 1}}' > "$work/sw_blades.json"
"$bin" sweep "$work/sw_blades.json" -o "$work/sw_blades" > /dev/null 2> "$work/sw_blades.err"; rc=$?
check "a sweep over number_of_blades runs (got $rc)" $rc
[ "$(grep -c '^rotorsens: note (at every point): number_of_blades has no effect' "$work/sw_blades.err")" = 1 ]
check "the sweep's console notes it once" $?
python3 -c "
import json; d = json.load(open('$work/sw_blades/sweep.json'))
noted = {n['point'] for n in d['notes'] if n['note'].startswith('number_of_blades has no effect')}
assert noted == {0, 1}, d['notes']" ; check "the sweep notes it at every point" $?

# -o never replaces what a run reads or another run wrote (each exit 2, nothing changed)
cp "$problems/flapping_blade.json" "$work/self.json"; cp "$work/self.json" "$work/self.orig"
"$bin" analyze "$work/self.json" -o "$work/self.json" > /dev/null 2> "$work/self.err"; rc=$?
check_exit 2 $rc "analyze -o its own spec exits 2"
cmp -s "$work/self.json" "$work/self.orig"; check "analyze -o its own spec leaves the spec as it was" $?
grep -q -- "-o $work/self.json: found the spec file itself" "$work/self.err"; check "the message names -o and the spec" $?
cp "$problems/optimize_flapping_blade_closed_form.json" "$work/cgself.json"; cp "$work/cgself.json" "$work/cgself.orig"
"$bin" check-gradients "$work/cgself.json" -o "$work/cgself.json" > /dev/null 2>&1; rc=$?
check_exit 2 $rc "check-gradients -o its own spec exits 2"
cmp -s "$work/cgself.json" "$work/cgself.orig"; check "check-gradients -o its own spec leaves the spec as it was" $?
cp "$work/self.orig" "$work/self.modes.csv"
"$bin" analyze "$work/self.modes.csv" -o "$work/self.json" > /dev/null 2>&1; rc=$?
check_exit 2 $rc "analyze whose modes table would replace the spec exits 2"
cmp -s "$work/self.modes.csv" "$work/self.orig"; check "the spec named like the modes table is kept" $?
(cd "$work" && "$bin" analyze "$problems/flapping_blade.json" -o "" > empty_o.out 2> empty_o.err); rc=$?
check_exit 2 $rc "an empty -o exits 2 (it wrote nothing, exit 0)"
grep -q -- "-o needs a file name (got an empty one)" "$work/empty_o.err"; check "an empty -o is named" $?
(cd "$work" && "$bin" optimize "$problems/optimize_flapping_blade_closed_form.json" -o "" > /dev/null 2>&1); rc=$?
check_exit 2 $rc "optimize with an empty -o exits 2"
[ ! -e "$work/rotorsens-optimize" ]; check "optimize with an empty -o writes no default directory" $?
mkdir -p "$work/a_dir"
"$bin" analyze "$work/a_dir" 2> "$work/dir.err"; rc=$?
check_exit 2 $rc "a directory as the spec exits 2"
grep -q "found '$work/a_dir', which is a directory" "$work/dir.err"; check "a directory as the spec is named so (not 'not valid JSON')" $?
python3 -c "print('{\"model\": {\"type\": \"flapping_blade\", \"parameters\": {\"lock_number\": ' + '['*200000 + ']'*200000 + '}}}')" > "$work/deep.json"
for command in analyze sweep; do
  "$bin" $command "$work/deep.json" -o "$work/deep_$command" > /dev/null 2> "$work/deep.err"; rc=$?
  check_exit 2 $rc "$command of a value nested 200000 deep exits 2 (it was SIGSEGV)"
  grep -q "/model/parameters/lock_number: found \[\[\[" "$work/deep.err"; check "$command names the deep value's path" $?
done
# -o that is not a regular file: a FIFO (as a device, /dev/null, was) is refused, not replaced by a
# regular file; a symbolic link is written through, to the file it names
mkfifo "$work/a_fifo"
"$bin" analyze "$problems/flapping_blade.json" -o "$work/a_fifo" > /dev/null 2> "$work/fifo.err"; rc=$?
check_exit 2 $rc "analyze -o a FIFO exits 2 (it replaced the FIFO by a regular file, exit 0)"
[ -p "$work/a_fifo" ]; check "the FIFO is still a FIFO" $?
grep -q "which exists and is not a regular file (a FIFO)" "$work/fifo.err"; check "the message says -o is not a regular file" $?
echo '{}' > "$work/link_target.json"; ln -s "$work/link_target.json" "$work/a_link.json"
"$bin" trim "$problems/forward_flight_rotor.json" -o "$work/a_link.json" > /dev/null 2>&1; rc=$?
check "trim -o a symbolic link runs (got $rc)" $rc
[ -L "$work/a_link.json" ] && grep -q '"trim"' "$work/link_target.json"
check "the result is written through the link to its file (the link was replaced, the file left stale)" $?
# a link to a file not written yet: the file is created through it (the link was replaced by the result)
ln -s "later_result.json" "$work/a_dangling_link.json"
"$bin" analyze "$problems/flapping_blade.json" -o "$work/a_dangling_link.json" > /dev/null 2>&1; rc=$?
check "analyze -o a dangling symbolic link runs (got $rc)" $rc
[ -L "$work/a_dangling_link.json" ] && grep -q '"modes"' "$work/later_result.json"
check "the result is written through the dangling link, which is kept" $?
# a dangling link into a missing directory: exit 2 before any work (it ran, then failed to write, exit 1)
ln -s "no_such_dir/result.json" "$work/a_link_nowhere.json"
"$bin" trim "$problems/forward_flight_rotor.json" -o "$work/a_link_nowhere.json" > /dev/null 2> "$work/link_nowhere.err"; rc=$?
check_exit 2 $rc "trim -o a link into a missing directory exits 2"
grep -q "a missing directory '.*no_such_dir' ('.*a_link_nowhere.json' links to '.*no_such_dir/result.json')" "$work/link_nowhere.err"
check "the message names the missing directory the link leads to" $?
# plot of a document with "tracks" but not a study's: bad input, not a run failure
mkdir -p "$work/not_a_study"; echo '{"tracks": [{"label": 3}], "axes": []}' > "$work/not_a_study/sweep.json"
"$bin" plot "$work/not_a_study" -o "$work/not_a_study_plots" > /dev/null 2> "$work/plot_bad.err"; rc=$?
check_exit 2 $rc "plot of a malformed sweep.json exits 2 (it was 'run failed', exit 1)"
grep -q "a JSON document not of a study's shape" "$work/plot_bad.err"; check "plot says the document is not a study's" $?
# optimize and sweep refuse each other's directories: the other run's spec.json was replaced, exit 0
cp "$work/opt/spec.json" "$work/opt_spec.orig"; cp "$work/sw_fail/spec.json" "$work/sw_spec.orig"
"$bin" sweep "$work/sw_fail.json" -o "$work/opt" > /dev/null 2> "$work/sw_into_opt.err"; rc=$?
check_exit 2 $rc "a sweep into an optimization's directory exits 2"
cmp -s "$work/opt/spec.json" "$work/opt_spec.orig"; check "the optimization's spec.json is kept" $?
grep -q "a directory that holds an optimization" "$work/sw_into_opt.err"; check "the sweep says the directory holds an optimization" $?
"$bin" optimize "$problems/optimize_flapping_blade_closed_form.json" -o "$work/sw_fail" > /dev/null 2> "$work/opt_into_sw.err"; rc=$?
check_exit 2 $rc "an optimization into a study's directory exits 2"
cmp -s "$work/sw_fail/spec.json" "$work/sw_spec.orig"; check "the study's spec.json is kept" $?
grep -q "a directory that holds a study" "$work/opt_into_sw.err"; check "the optimization says the directory holds a study" $?
"$bin" sweep --resume -o "$work/sw_fail" > /dev/null 2>&1; check "the study can still be resumed" $?
# a fresh optimization in a run's directory keeps every earlier run whole, resumable: the third
# start overwrote the first run's history (history.previous.jsonl), and each its spec and result
for start in 4.0 5.0 6.0; do
  sed "s/\"initial\": 4.0/\"initial\": $start/" "$problems/optimize_flapping_blade_closed_form.json" > "$work/rerun_$start.json"
  "$bin" optimize "$work/rerun_$start.json" -o "$work/reruns" > "$work/rerun_$start.txt" 2>&1
done
python3 -c "
import json
first = lambda d: json.loads(open('$work/reruns/' + d + 'history.jsonl').readline())['design']['lock_number']
assert [first('previous.1/'), first('previous.2/'), first('')] == [4.0, 5.0, 6.0]
for d, x in (('previous.1/', 4.0), ('previous.2/', 5.0)):
    assert json.load(open('$work/reruns/' + d + 'spec.json'))['design']['variables'][0]['initial'] == x
    assert json.load(open('$work/reruns/' + d + 'result.json'))['optimizer']['success']
"; check "each earlier run is kept whole in DIR/previous.N (spec, history, result)" $?
grep -q "the previous run (its spec.json, history.jsonl and result.json) is kept in $work/reruns/previous.2" "$work/rerun_6.0.txt"
check "the third start says where the second run is kept" $?
# its plot script goes with it and redraws its own plot (it stayed behind, overwritten by the next run)
if command -v gnuplot > /dev/null; then
  [ -f "$work/reruns/previous.1/convergence.gp" ] && rm -f "$work/reruns/previous.1/convergence.png" &&
    (cd "$work/reruns/previous.1" && gnuplot convergence.gp) && [ -s "$work/reruns/previous.1/convergence.png" ] &&
    ! grep -q "$work/reruns/convergence" "$work/reruns/previous.1/convergence.gp"
  check "a kept run's convergence.gp is kept with it and names its own files" $?
fi
"$bin" optimize --resume -o "$work/reruns/previous.1" > "$work/rerun_resume.txt" 2>&1; rc=$?
check "a kept run resumes (got $rc)" $rc
grep -q "lock_number = 10.11928" "$work/rerun_resume.txt"; check "the kept run replays to its optimum" $?
# a mode the model never has is found when the spec is read: nothing is written
[ ! -e "$work/nomode" ]; check "an unknown objective mode leaves no directory" $?
md5sum "$work/reruns/history.jsonl" "$work/reruns/spec.json" > "$work/reruns.md5"
"$bin" optimize "$work/nomode.json" -o "$work/reruns" > /dev/null 2>&1; rc=$?
check_exit 2 $rc "an unknown objective mode in a run's directory exits 2"
md5sum -c --quiet "$work/reruns.md5" && [ ! -e "$work/reruns/previous.3" ]
check "an unknown objective mode leaves the run's directory as it was" $?

# trim alone gives the model's caveats, as analyze does in floquet.notes: above advance_ratio 0.55
# the reverse-flow aerodynamics are not adequate (μ = 0.9 trimmed with no word)
python3 -c "
import json; s = json.load(open('$problems/forward_flight_rotor.json')); s['model']['parameters']['advance_ratio'] = 0.6
json.dump(s, open('$work/trim_fast.json', 'w'))"
"$bin" trim "$work/trim_fast.json" -o "$work/trim_fast_out.json" > "$work/trim_fast.out" 2>&1; rc=$?
check "trim at advance_ratio 0.6 runs (got $rc)" $rc
python3 -c "
import json; d = json.load(open('$work/trim_fast_out.json')); assert d['trim']['converged']
assert len(d['notes']) == 1 and 'above 0.55' in d['notes'][0], d['notes']" && grep -q "note: advance_ratio 0.6 is above 0.55" "$work/trim_fast.out"
check "trim at advance_ratio 0.6 writes and prints the reverse-flow caveat" $?
"$bin" trim "$problems/forward_flight_rotor.json" -o "$work/trim_nominal_out.json" > /dev/null 2>&1
python3 -c "import json; assert json.load(open('$work/trim_nominal_out.json'))['notes'] == []"
check "trim at the nominal advance ratio has no caveat" $?

echo "$passed passed, $failed failed"
[ $failed = 0 ]
