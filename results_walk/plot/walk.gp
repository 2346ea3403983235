# dir: the results folder (by default the parent of this script's folder);
# sfx: appended to every figure's name (quadtrack draws to .partial, then renames).
if (!exists("dir")) {
  i = strlen(ARG0); while (i > 0 && ARG0[i:i] ne '/') { i = i - 1 }
  dir = (i > 1 ? ARG0[1:i-1] : (i == 1 ? '' : '.')) . '/..'
}
if (!exists("sfx")) sfx = ''
# quadtrack walk figures; redraw with: gnuplot <results>/plot/walk.gp
set terminal pngcairo size 1000,800 enhanced font 'DejaVu Sans,11'
set key outside right top box opaque; set grid
set output (dir . '/walk_top_view.png' . sfx)
set title 'walk: path, footholds and the support polygon at each leg lift (top view)'
set xlabel 'x [m]'; set ylabel 'y [m]'; set size ratio -1
set datafile separator whitespace
plot (dir . '/plot/walk_support.dat') using 1:2 with lines lw 0.5 lc rgb '#90c0ff' title 'support polygons at lifts', (dir . '/plot/walk_path.dat') using 1:2 with lines lw 1 dt 2 lc rgb '#808080' title 'planned path', (dir . '/plot/walk_footholds.dat') using 1:2 with points pt 7 ps 0.3 lc rgb '#c00000' title 'footholds', (dir . '/plot/walk_com.dat') using 1:2 with lines lw 1.5 lc rgb 'black' title 'CoM'
set output; unset object; set size noratio; set datafile separator ','
set output (dir . '/walk_margin.png' . sfx)
set multiplot layout 2,1 title 'static stability margin (McGhee-Frank): signed distance of the CoM to the support polygon'
set xlabel 't [s]'; set ylabel 'margin [m]'
margin_plot = "plot (dir . '/body.csv') using 1:7 every ::1 with lines lw 1 title 'margin', 0.02 with lines dt 2 lc rgb 'red' title 'gait.min\\_margin', 0 with lines lc rgb 'black' notitle"
set title 'the whole walk'; eval margin_plot
set title 'the first 4 cycles'; set xrange [0:8.8]; eval margin_plot
unset multiplot; set autoscale x; set output
set output (dir . '/walk_tracking_error.png' . sfx)
set title 'tracking error |e| = |p_d - p_e| per leg (eq. 12)'
set ylabel '|e| [m]'; set logscale y; set format y '%.0e'
set datafile separator whitespace
plot (dir . '/plot/walk_error.dat') using 1:2 with lines lw 1 title 'front\_left', (dir . '/plot/walk_error.dat') using 1:3 with lines lw 1 title 'front\_right', (dir . '/plot/walk_error.dat') using 1:4 with lines lw 1 title 'rear\_left', (dir . '/plot/walk_error.dat') using 1:5 with lines lw 1 title 'rear\_right'
set output; unset logscale y; set format y '%g'
set output (dir . '/walk_joints.png' . sfx)
set title 'joint angles of front\_left'
set ylabel 'angle [rad]'
plot for [i=2:4] (dir . '/plot/walk_joints.dat') using 1:i with lines lw 1.5 title sprintf('q_%d', i-1)
set output
