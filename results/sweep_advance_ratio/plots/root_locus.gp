set terminal pngcairo size 900,600 enhanced font 'DejaVu Sans,11'
set grid
set key outside right top noenhanced
set output 'results/sweep_advance_ratio/plots/root_locus.png'
set title 'Root locus of the tracked modes over the study (open: frequency-locked)' noenhanced
set xlabel 'Re λ (per rev)'
set ylabel 'Im λ (per rev)'
plot 'results/sweep_advance_ratio/plots/track_0.dat' using 2:($5 == 0 ? $3 : 1/0) with linespoints pt 7 ps 0.7 lc 1 title 'pitch (track 0)', 'results/sweep_advance_ratio/plots/track_0.dat' using 2:($5 == 1 ? $3 : 1/0) with points pt 6 ps 1.2 lc 1 notitle, 'results/sweep_advance_ratio/plots/track_2.dat' using 2:($5 == 0 ? $3 : 1/0) with linespoints pt 7 ps 0.7 lc 2 title 'flap (track 2)', 'results/sweep_advance_ratio/plots/track_2.dat' using 2:($5 == 1 ? $3 : 1/0) with points pt 6 ps 1.2 lc 2 notitle, 'results/sweep_advance_ratio/plots/track_3.dat' using 2:($5 == 1 ? $3 : 1/0) with points pt 6 ps 1.2 lc 2 notitle, 'results/sweep_advance_ratio/plots/track_4.dat' using 2:($5 == 0 ? $3 : 1/0) with linespoints pt 7 ps 0.7 lc 4 title 'lag (track 4)', 'results/sweep_advance_ratio/plots/track_4.dat' using 2:($5 == 1 ? $3 : 1/0) with points pt 6 ps 1.2 lc 4 notitle
