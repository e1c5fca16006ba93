set terminal pngcairo size 900,600
set output '/work/steer/results/steering/fig6_smoke.png'
set title 'curvature_per_m vs h_ref' noenhanced
set xlabel 'h_ref' noenhanced
set ylabel 'curvature_per_m' noenhanced
set key left top
set grid
plot '/work/steer/results/steering/fig6_smoke.dat' index 0 using 1:2:3 with yerrorlines lc 1 title 'v_ref = 0.65' noenhanced, '' index 0 using 1:4 with points pt 6 ps 2.5 lc 1 title 'collided > 0' noenhanced, \
     '/work/steer/results/steering/fig6_smoke.dat' index 1 using 1:2:3 with yerrorlines lc 2 title 'v_ref = 0.85' noenhanced, '' index 1 using 1:4 with points pt 6 ps 2.5 lc 2 title '' noenhanced
