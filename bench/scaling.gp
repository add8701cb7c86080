# scaling.gp - ns per body against the number of bodies, from the CSVs of bench_core (and
# bench_fd when present). Run by `make bench`: gnuplot -e "dir='BUILD/bench'" bench/scaling.gp
if (!exists("dir")) dir = 'build/native/bench'
set datafile separator ','
set terminal pngcairo size 1000,620 font ',11'
set logscale x
set grid
set key outside right
set xlabel 'bodies'
set ylabel 'ns per body (median)'
core = dir.'/core.csv'
fd = dir.'/fd.csv'
# rows of one model and algorithm: x = bodies, y = ns/body
sel(m, a) = sprintf('< awk -F, ''$1=="%s" && $3=="%s" {print $2","$5}'' %s', m, a, core)
self(m, a) = sprintf('< awk -F, ''$1=="%s" && $3=="%s" {print $2","$5}'' %s 2>/dev/null', m, a, fd)

set output dir.'/scaling_chain.png'
set title 'revolute chains: cost per body'
plot sel('chain_revolute', 'rnea') u 1:2 w lp lw 2 t 'RNEA', \
     sel('chain_revolute', 'crba') u 1:2 w lp lw 2 t 'CRBA (O(n^2) on a chain)', \
     self('chain_revolute', 'aba') u 1:2 w lp lw 2 t 'ABA'

set output dir.'/scaling_tree.png'
set title 'random trees: cost per body'
plot sel('tree_rev_prism', 'rnea') u 1:2 w lp lw 2 t 'RNEA, revolute/prismatic tree', \
     sel('tree_rev_prism', 'crba') u 1:2 w lp lw 2 t 'CRBA, revolute/prismatic tree', \
     sel('tree_all_floating', 'rnea') u 1:2 w lp lw 2 t 'RNEA, all joint types, floating base', \
     self('tree_rev_prism', 'aba') u 1:2 w lp lw 2 t 'ABA, revolute/prismatic tree'

# bench_flatness: ns/body over the smallest model's, in interleaved rounds (clock drift cancels)
flat = dir.'/flatness.csv'
self2(m, a) = sprintf('< awk -F, ''$1=="%s" && $3=="%s" {print $2","$5}'' %s 2>/dev/null', m, a, flat)
set output dir.'/scaling_ratio.png'
set title 'cost per body relative to the 10-body model (median of interleaved rounds)'
set ylabel 'ns per body / ns per body at 10 bodies'
set yrange [0.6:1.8]
plot self2('chain_revolute', 'rnea') u 1:2 w lp lw 2 lc 1 t 'RNEA, revolute chain', \
     self2('tree_rev_prism', 'rnea') u 1:2 w lp lw 2 lc 2 t 'RNEA, revolute/prismatic tree', \
     self2('tree_all_floating', 'rnea') u 1:2 w lp lw 2 lc 3 t 'RNEA, all joint types, floating base', \
     self2('chain_revolute', 'aba') u 1:2 w lp lw 1 dt 3 lc 1 t 'ABA, revolute chain', \
     self2('tree_rev_prism', 'aba') u 1:2 w lp lw 1 dt 3 lc 2 t 'ABA, revolute/prismatic tree', \
     self2('tree_all_floating', 'aba') u 1:2 w lp lw 1 dt 3 lc 3 t 'ABA, all joint types', \
     1.25 w l dt 2 lc rgb 'gray' t 'aim: +25 %'
