set terminal pngcairo size 900,650 enhanced font 'DejaVu Sans,11'
set key at screen 0.45,0.1 center horizontal maxrows 1 noenhanced
set output 'results/sweep_precone_torque_offset/plots/contour_lag_decay_rate.png'
set title 'Decay rate −Re λ of the lag mode (per rev); x: frequency-locked, there its least damped root' noenhanced
set xlabel 'precone' noenhanced
set ylabel 'torque_offset' noenhanced
set view map
set contour base
set cntrparam levels 12
unset clabel
set bmargin 6
set pm3d interpolate 4,4
set palette rgbformulae 33,13,10
set cbrange [0.02398188315:0.02450305367]
set zrange [0.02398188315:0.02450305367]
splot 'results/sweep_precone_torque_offset/plots/contour.dat' using 1:2:3 with pm3d notitle, 'results/sweep_precone_torque_offset/plots/contour.dat' using 1:2:3 with lines nosurface lc rgb 'black' title 'contours', 'results/sweep_precone_torque_offset/plots/contour.dat' using 1:2:(0.02450305367) with points pt 7 ps 0.4 lc rgb 'gray30' nocontours title 'study points', 'results/sweep_precone_torque_offset/plots/contour_locked.dat' using 1:2:(0.02450305367) with points pt 2 ps 1.5 lw 2 lc rgb 'black' nocontours title 'frequency-locked', 'results/sweep_precone_torque_offset/plots/contour_optimum.dat' using 1:2:(0.02450305367) with points pt 3 ps 3 lw 3 lc rgb 'red' nocontours title 'optimum (optimize)'
