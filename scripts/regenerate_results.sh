#!/usr/bin/env bash
# Regenerates everything in results/ from the current build (tables, CSVs, PNG figures).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
./build/rotorsens_paper_report results
gnuplot scripts/plot_fig1.gp
./build/rotorsens_forward_flight_report results
gnuplot scripts/plot_forward_flight.gp
./build/rotorsens_optimizer_comparison results
rm -rf results/default_optimization
./build/rotorsens optimize -o results/default_optimization
rm -f results/default_optimization/convergence.gp results/default_optimization/convergence.dat
# Design-space studies (about 1.5 min on 2 cores): the Table 3 sweep and the precone x torque-offset map.
rm -rf results/sweep_advance_ratio results/sweep_precone_torque_offset results/optimize_precone_torque_offset
./build/rotorsens sweep problems/sweep_advance_ratio.json -o results/sweep_advance_ratio
./build/rotorsens optimize problems/optimize_precone_torque_offset.json -o results/optimize_precone_torque_offset
./build/rotorsens sweep problems/sweep_precone_torque_offset.json -o results/sweep_precone_torque_offset
./build/rotorsens plot results/sweep_precone_torque_offset --optimum results/optimize_precone_torque_offset/result.json
rm -f results/optimize_precone_torque_offset/convergence.gp results/optimize_precone_torque_offset/convergence.dat
find results/sweep_advance_ratio results/sweep_precone_torque_offset -name '*.gp.log' -delete
./build/rotorsens_sweep_report results
echo "results/ regenerated"
