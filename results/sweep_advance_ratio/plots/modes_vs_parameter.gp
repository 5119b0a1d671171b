set terminal pngcairo size 900,900 enhanced font 'DejaVu Sans,11'
set grid
set key outside right top noenhanced
set output 'results/sweep_advance_ratio/plots/modes_vs_advance_ratio.png'
set multiplot layout 2,1
set title 'Decay rate −Re λ of the tracked modes'."\n".'(lines: where locked, the least damped root of the label; open: each locked root)' noenhanced
set xlabel 'advance_ratio' noenhanced
set ylabel '−Re λ (per rev)'
plot 'results/sweep_advance_ratio/plots/track_0.dat' using 1:6 with lines lw 2 lc 1 title 'pitch (track 0)', 'results/sweep_advance_ratio/plots/track_0.dat' using 1:($5 == 1 ? $4 : 1/0) with points pt 6 ps 1.3 lc 1 notitle, 'results/sweep_advance_ratio/plots/track_2.dat' using 1:6 with lines lw 2 lc 2 title 'flap (track 2)', 'results/sweep_advance_ratio/plots/track_2.dat' using 1:($5 == 1 ? $4 : 1/0) with points pt 6 ps 1.3 lc 2 notitle, 'results/sweep_advance_ratio/plots/track_3.dat' using 1:($5 == 1 ? $4 : 1/0) with points pt 6 ps 1.3 lc 2 notitle, 'results/sweep_advance_ratio/plots/track_4.dat' using 1:6 with lines lw 2 lc 4 title 'lag (track 4)', 'results/sweep_advance_ratio/plots/track_4.dat' using 1:($5 == 1 ? $4 : 1/0) with points pt 6 ps 1.3 lc 4 notitle
set title 'Frequency Im λ on the tracked (continuous) branch' noenhanced
set xlabel 'advance_ratio' noenhanced
set ylabel 'Im λ (per rev)'
plot 'results/sweep_advance_ratio/plots/track_0.dat' using 1:3 with lines lw 2 lc 1 title 'pitch (track 0)', 'results/sweep_advance_ratio/plots/track_0.dat' using 1:($5 == 1 ? $3 : 1/0) with points pt 6 ps 1.3 lc 1 notitle, 'results/sweep_advance_ratio/plots/track_2.dat' using 1:3 with lines lw 2 lc 2 title 'flap (track 2)', 'results/sweep_advance_ratio/plots/track_2.dat' using 1:($5 == 1 ? $3 : 1/0) with points pt 6 ps 1.3 lc 2 notitle, 'results/sweep_advance_ratio/plots/track_3.dat' using 1:($5 == 1 ? $3 : 1/0) with points pt 6 ps 1.3 lc 2 notitle, 'results/sweep_advance_ratio/plots/track_4.dat' using 1:3 with lines lw 2 lc 4 title 'lag (track 4)', 'results/sweep_advance_ratio/plots/track_4.dat' using 1:($5 == 1 ? $3 : 1/0) with points pt 6 ps 1.3 lc 4 notitle
unset multiplot
