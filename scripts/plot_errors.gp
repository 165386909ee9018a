# relMSE against render time and against primary rays, log-log, one curve per method, from the
# errors.csv that `fdof compare` writes (columns method,seconds,primary_rays,relmse,rmse,psnr,ssim).
# Variables (gnuplot -e): csv = the CSV, outdir = where the PNGs go, methods = method names
# separated by spaces, in legend order. scripts/plot_errors.sh sets them.
if (!exists("csv")) csv = "errors.csv"
if (!exists("outdir")) outdir = "."
if (!exists("methods")) methods = "stratified adaptive-lens blur fourier"

set datafile separator ","
set terminal pngcairo size 960,640 enhanced font ",12"
set logscale xy
set grid xtics ytics mxtics mytics lc rgb "#dddddd"
set key top right box opaque
set ylabel "relMSE = mean (x - y)^2 / (y^2 + 0.01)"
set format x "10^{%L}"
set format y "10^{%L}"
set style data linespoints
set pointsize 1.2

select(m, v) = (strcol(1) eq m) ? v : NaN

set output outdir."/error_vs_time.png"
set title "Error against render time"
set xlabel "render time (s)"
plot for [i=1:words(methods)] csv every ::1 using (select(word(methods, i), $2)):(select(word(methods, i), $4)) \
     lw 2 pt (i + 4) title word(methods, i)

set output outdir."/error_vs_rays.png"
set title "Error against primary rays"
set xlabel "primary rays"
plot for [i=1:words(methods)] csv every ::1 using (select(word(methods, i), $3)):(select(word(methods, i), $4)) \
     lw 2 pt (i + 4) title word(methods, i)
