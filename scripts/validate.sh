#!/usr/bin/env bash
# Regenerates docs/validation.md, and the pictures docs/*.png, from nothing:
#
#   bash scripts/validate.sh [OUT_DIR]      # default OUT_DIR = out/validation
#
# It puts noise of known size on surfaces (generate, perturb), estimates it with vbnoise and with
# the two simple peers over the same k = 100 neighbourhoods (estimate --method vb|plane|jet2),
# scores every estimate against the truth (compare), estimates the real bunny scans, renders the
# pictures (render), and writes the whole of docs/validation.md from the numbers the CLI printed.
# Only the vbnoise CLI, bash and POSIX tools (awk, sed, grep) are used; the JSON summaries are
# flattened with awk. Rows that need ../shared/data are skipped, with a message in the doc, when
# that folder is absent (VBNOISE_DATA overrides its location). Builds the CLI first if missing.
# Intermediate files (noisy sets, estimates, logs, results.tsv) go to OUT_DIR.
set -euo pipefail

caller_pwd=$PWD
ROOT=$(cd "$(dirname "$0")/.." && pwd)
OUT=${1:-$ROOT/out/validation}
case $OUT in /*) ;; *) OUT=$caller_pwd/$OUT ;; esac
cd "$ROOT"

DATA=${VBNOISE_DATA:-$ROOT/../shared/data}
VB=$ROOT/build/vbnoise
DOC=$ROOT/docs/validation.md
SEED=1
K=100
SPHERE_POINTS=20000
FANDISK_SAMPLES=100000
RAMP=0.25:2.5
PNG_W=800
PNG_H=600

if [ ! -x "$VB" ]; then
    echo "validate: $VB missing, building it (scripts/build.sh)" >&2
    bash scripts/build.sh
fi
mkdir -p "$OUT" "$ROOT/docs"
RES=$OUT/results.tsv
printf 'group\tmodel\tset\tmethod\tpoints\tclean_d\td\tpt_mean\tpt_var\tfit_mean\tfit_var\tfits\tm4\trms\tbias\tpearson\tspearman\tmedrel\trmse\ttime\tadded\tnormals\tfits_ok\n' > "$RES"
start_s=$(date +%s)

have_data=0
[ -d "$DATA/meshes" ] && [ -d "$DATA/points" ] && [ -d "$DATA/stanford-bunny-scans" ] && have_data=1

log() { echo "validate: $*" >&2; }

# flatten FILE.json -> FILE.kv: one "path<TAB>value" line per JSON scalar (objects joined by '.',
# array elements by their index). Made for the CLI's pretty-printed JSON: one key per line.
flatten() {
    awk '
    function path(   p, i) { p = ""; for (i = 2; i <= d; i++) p = p name[i] "."; return p }
    BEGIN { d = 0 }
    {
        s = $0; sub(/^[ \t]+/, "", s); sub(/[ \t]*,?[ \t]*$/, "", s)
        if (s == "") next
        if (s == "{" || s == "[") {
            nm = (d > 0 && isarr[d]) ? cnt[d]++ : ""
            d++; name[d] = nm; isarr[d] = (s == "["); cnt[d] = 0; next
        }
        if (s == "}" || s == "]") { d--; next }
        if (match(s, /^"[^"]*": */)) {
            key = substr(s, 2, RLENGTH - 1); sub(/": *$/, "", key)
            val = substr(s, RLENGTH + 1)
            if (val == "{" || val == "[") { d++; name[d] = key; isarr[d] = (val == "["); cnt[d] = 0; next }
            gsub(/^"|"$/, "", val)
            print path() key "\t" val
            next
        }
        print path() cnt[d]++ "\t" s
    }' "$1" > "${1%.json}.kv"
}

# truth NAME ARGS...: vbnoise generate|perturb ARGS -o OUT/NAME.ply; sets CLEAN_D (the clean
# points' d, which the noise was measured in) from its "clean d = ..." line.
truth() {
    local name=$1; shift
    "$VB" "$@" -o "$OUT/$name.ply" --seed "$SEED" > "$OUT/$name.log"
    CLEAN_D=$(sed -n 's/.*clean d = \([0-9.eE+-]*\).*/\1/p' "$OUT/$name.log" | head -n 1)
    [ -n "$CLEAN_D" ] || { log "no 'clean d' in $OUT/$name.log"; exit 1; }
}

# record GROUP MODEL SET METHOD ADDED NORMALS EST_KV CMP_KV CLEAN_D: one row of results.tsv, in
# units of CLEAN_D (means, variances, RMS, RMSE) or unitless (bias, correlations).
record() {
    awk -F'\t' -v g="$1" -v mo="$2" -v st="$3" -v me="$4" -v ad="$5" -v nr="$6" -v cd="$9" '
    function v(x) { return (x == "" || x == "null") ? "n/a" : x }
    FNR == NR { e[$1] = $2; next }
    { c[$1] = $2 }
    END {
        d = e["mean_spacing_d"]; r = d / cd
        fits = e["fits"] + 0
        ok = e["fit_status.ok"] + 0
        m4 = (ok > 0) ? e["fit_lattice_m.4"] / ok : "n/a"
        fm = (fits > 0) ? e["sigma_over_d.fits.mean"] * r : "n/a"
        fv = (fits > 0) ? e["sigma_over_d.fits.variance"] * r * r : "n/a"
        rms = ("displacement_rms" in c) ? c["displacement_rms"] / cd : "n/a"
        rmse = ("rmse_over_d" in c) ? c["rmse_over_d"] * r : "n/a"
        printf "%s\t%s\t%s\t%s\t%s\t%s\t%.10g\t%.10g\t%.10g\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\n",
            g, mo, st, me, e["points"], cd, d,
            e["sigma_over_d.points.mean"] * r, e["sigma_over_d.points.variance"] * r * r,
            fm, fv, fits, m4, rms, v(c["bias"]), v(c["pearson"]), v(c["spearman"]),
            v(c["median_relative_error"]), rmse, e["times_s.total"], ad, nr, ok
    }' "$7" "$8" >> "$RES"
}

# score GROUP MODEL SET ADDED TRUTH [ESTIMATE OPTIONS]: estimates OUT/TRUTH.ply with vb, plane and
# jet2 over the same k neighbourhoods, compares each with the truth, records the rows and writes
# the 10-bin profile (in clean d) to OUT/TRUTH_METHOD.profile.
score() {
    local group=$1 model=$2 set=$3 added=$4 name=$5; shift 5
    local m base normals=pca
    for m in vb plane jet2; do
        base=$OUT/${name}_$m
        "$VB" estimate "$OUT/$name.ply" -o "$base.ply" --method "$m" --k "$K" --quiet \
            --json "$base.json" "$@"
        "$VB" compare "$base.ply" "$OUT/$name.ply" --json "$base.cmp.json" > "$base.cmp.txt"
        flatten "$base.json"; flatten "$base.cmp.json"
        normals=$(awk -F'\t' '$1 == "normals" { print $2 }' "$base.kv")
        record "$group" "$model" "$set" "$m" "$added" "$normals" "$base.kv" "$base.cmp.kv" "$CLEAN_D"
        awk -F'\t' -v cd="$CLEAN_D" '
            function u(x) { return (x == "" || x == "null") ? "n/a" : sprintf("%.10g", x / cd) }
            { split($1, p, "."); if (p[1] == "profile") f[p[2], p[3]] = $2; if (p[1] == "profile" && p[2] + 1 > nb) nb = p[2] + 1 }
            END { for (i = 0; i < nb; i++)
                    printf "%d\t%s\t%s\t%s\t%s\t%s\n", i, u(f[i, "truth_lo"]), u(f[i, "truth_hi"]),
                        f[i, "count"], u(f[i, "mean_truth"]), u(f[i, "mean_estimate"]) }' \
            "$base.cmp.kv" > "$base.profile"
    done
    log "$model set $set done"
}

set_sigma() { case $1 in 0) echo 0 ;; A) echo 0.5 ;; B) echo 1.0 ;; C) echo 2.0 ;; esac; }

# ---------------------------------------------------------------------------------------------
# 1. Table 1 sets 0, A, B, C and 2. set D on the smooth models and fandisk
for s in 0 A B C; do
    sg=$(set_sigma $s)
    truth "sphere_$s" generate sphere --points "$SPHERE_POINTS" --sigma "$sg"
    score t1 sphere "$s" "$sg" "sphere_$s"
    truth "torus_$s" generate torus --points "$SPHERE_POINTS" --sigma "$sg"
    score t1 torus "$s" "$sg" "torus_$s"
    if [ $have_data = 1 ]; then
        truth "elephant_$s" perturb "$DATA/meshes/elephant.off" --sigma "$sg"
        score t1 elephant "$s" "$sg" "elephant_$s"
        truth "fandisk_$s" perturb "$DATA/meshes/fandisk.off" --sample "$FANDISK_SAMPLES" --sigma "$sg"
        score t1 fandisk "$s" "$sg" "fandisk_$s"
    fi
done
truth sphere_D generate sphere --points "$SPHERE_POINTS" --ramp "$RAMP" --axis x
score D sphere D "$RAMP" sphere_D
truth torus_D generate torus --points "$SPHERE_POINTS" --ramp "$RAMP" --axis x
score D torus D "$RAMP" torus_D
if [ $have_data = 1 ]; then
    truth elephant_D perturb "$DATA/meshes/elephant.off" --ramp "$RAMP" --axis x
    score D elephant D "$RAMP" elephant_D
    truth fandisk_D perturb "$DATA/meshes/fandisk.off" --sample "$FANDISK_SAMPLES" --ramp "$RAMP" --axis x
    score D fandisk D "$RAMP" fandisk_D
    FANDISK_D_CLEAN_D=$CLEAN_D
    # 3. sharp features: the cube, with PCA normals and with its given (exact) normals
    truth cube_D perturb "$DATA/points/cube.pwn" --ramp "$RAMP" --axis x
    score sharp cube D "$RAMP" cube_D
    truth cube_Dn perturb "$DATA/points/cube.pwn" --ramp "$RAMP" --axis x --normals
    score sharp "cube, given normals" D "$RAMP" cube_Dn --normals given

    # 4. the real bunny: the ten scans merged per bun.conf
    for m in vb plane jet2; do
        base=$OUT/bunny_$m
        "$VB" estimate "$DATA/stanford-bunny-scans/bun.conf" -o "$base.ply" --method "$m" --k "$K" \
            --quiet --json "$base.json"
        flatten "$base.json"
        bd=$(awk -F'\t' '$1 == "mean_spacing_d" { print $2 }' "$base.kv")
        record bunny bunny real "$m" - pca "$base.kv" /dev/null "$bd"
        log "bunny $m done"
    done
    BUNNY_D=$bd

    # 5. pictures
    render() { "$VB" render "$@" --width "$PNG_W" --height "$PNG_H" > /dev/null; }
    rng() { awk -v d="$1" -v lo="$2" -v hi="$3" 'BEGIN { printf "%.6g:%.6g", lo * d, hi * d }'; }
    render "$OUT/bunny_vb.ply" -o docs/bunny_sigma.png --by scalar_sigma --view z --range "$(rng "$BUNNY_D" 0 1.25)"
    render "$OUT/bunny_vb.ply" -o docs/bunny_lattice.png --by scalar_lattice --view z --range 4:8
    render "$OUT/bunny_vb.ply" -o docs/bunny_sigma_hist.png --histogram --bins 50 --range "$(rng "$BUNNY_D" 0 2)"
    render "$OUT/fandisk_D.ply" -o docs/fandisk_D_truth.png --by scalar_true_sigma --view y --range "$(rng "$FANDISK_D_CLEAN_D" 0 3)"
    render "$OUT/fandisk_D_vb.ply" -o docs/fandisk_D_sigma.png --by scalar_sigma --view y --range "$(rng "$FANDISK_D_CLEAN_D" 0 3)"
    render "$OUT/fandisk_D_vb.ply" -o docs/fandisk_D_lattice.png --by scalar_lattice --view y --range 4:8
    render "$OUT/fandisk_D_vb.ply" -o docs/fandisk_D_sigma_hist.png --histogram --bins 50 --range "$(rng "$FANDISK_D_CLEAN_D" 0 4)"
    for p in bunny_sigma bunny_lattice bunny_sigma_hist fandisk_D_truth fandisk_D_sigma fandisk_D_lattice fandisk_D_sigma_hist; do
        sz=$(wc -c < "docs/$p.png")
        [ "$sz" -lt 300000 ] || log "warning: docs/$p.png is $sz bytes (over 300 KB)"
    done
    log "pictures done"
else
    log "$DATA not found: skipping elephant, fandisk, cube, bunny and the pictures"
fi
end_s=$(date +%s)

# ---------------------------------------------------------------------------------------------
# The document. Every number below is read from results.tsv / the profiles, except the paper's
# (method.md §5), which are constants here.
cpu=$(sed -n 's/^model name[[:space:]]*: //p' /proc/cpuinfo 2>/dev/null | head -n 1)
[ -n "$cpu" ] || cpu=unknown
rev=unknown
if command -v git > /dev/null && git -C "$ROOT" rev-parse --short HEAD > /dev/null 2>&1; then
    rev=$(git -C "$ROOT" rev-parse --short HEAD)
    git -C "$ROOT" diff --quiet HEAD -- src include CMakeLists.txt 2>/dev/null || rev="$rev plus uncommitted changes to src/, include/ or CMakeLists.txt"
fi
vbver=$("$VB" --version 2>/dev/null | head -n 1 || true)

# Shared awk formatting helpers.
AWKLIB='
function isnum(x) { return x != "" && x != "n/a" && x != "-" }
function f(x, n) { return isnum(x) ? sprintf("%." n "f", x) : "n/a" }
function mv(m, v) { return isnum(m) ? sprintf("%.3f (%.4f)", m, v) : "n/a" }
function pct(x) { return isnum(x) ? sprintf("%+.1f%%", 100 * x) : "n/a" }
function abs(x) { return x < 0 ? -x : x }
'

# t1table SET: the Table 1 comparison for one set, the paper's two models first.
t1table() {
    awk -F'\t' -v set="$1" "$AWKLIB"'
    BEGIN {
        pm["0"] = "0.232 (0.257)|0.059 (0.032)"; pm["A"] = "0.657 (0.182)|0.529 (0.023)"
        pm["B"] = "1.128 (0.135)|1.010 (0.020)"; pm["C"] = "2.054 (0.086)|1.927 (0.020)"
        mb["0"] = "0.232|0.059"; mb["A"] = "0.657|0.529"; mb["B"] = "1.128|1.010"; mb["C"] = "2.054|1.927"
        nom["0"] = 0; nom["A"] = 0.5; nom["B"] = 1.0; nom["C"] = 2.0
        split(pm[set], P, "|"); split(mb[set], M, "|")
        print "| model | points | d noisy / d clean | realised RMS | vb per point | vb per fit | plane | jet2 | bias vb | bias plane | bias jet2 |"
        print "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
        for (i = 1; i <= 2; i++) {
            eff = 0.957 * nom[set]
            printf "| paper: %s (per fit) | | | %s | | %s | | | %s | | |\n", (i == 1 ? "Bulldog" : "Bimba"),
                (set == "0" ? "0" : sprintf("%.3f (0.957 × %s)", eff, nom[set])), P[i],
                (set == "0" ? "n/a" : pct(M[i] / eff - 1))
        }
    }
    $1 == "t1" && $3 == set {
        k = $2; if (!(k in seen)) { seen[k] = 1; order[++n] = k }
        pts[k] = $5; ratio[k] = $7 / $6; rms[k] = $14
        mm[k, $4] = $8; vv[k, $4] = $9; b[k, $4] = $15
        if ($4 == "vb") { fm[k] = $10; fv[k] = $11 }
    }
    END {
        for (i = 1; i <= n; i++) {
            k = order[i]
            printf "| %s | %d | %.3f | %.3f | %s | %s | %s | %s | %s | %s | %s |\n", k, pts[k], ratio[k], rms[k],
                mv(mm[k, "vb"], vv[k, "vb"]), mv(fm[k], fv[k]), mv(mm[k, "plane"], vv[k, "plane"]),
                mv(mm[k, "jet2"], vv[k, "jet2"]), pct(b[k, "vb"]), pct(b[k, "plane"]), pct(b[k, "jet2"])
        }
    }' "$RES"
}

# dtable GROUP: one row per model and method of a ramp set.
dtable() {
    awk -F'\t' -v grp="$1" "$AWKLIB"'
    BEGIN {
        print "| model | normals | method | points | mean (var) | realised RMS | bias | Pearson | Spearman | median rel. error | RMSE |"
        print "|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|"
    }
    $1 == grp {
        printf "| %s | %s | %s | %d | %s | %.3f | %s | %s | %s | %s | %s |\n", $2, $22, $4, $5, mv($8, $9), $14,
            pct($15), f($16, 3), f($17, 3), f($18, 3), f($19, 3)
    }' "$RES"
}

# ptable NAME: the 10-bin profile of truth against the three estimates, in clean d.
ptable() {
    local b=$OUT/$1
    echo "| truth from | to | points | mean truth | vb | plane | jet2 |"
    echo "|---:|---:|---:|---:|---:|---:|---:|"
    paste "$b"_vb.profile "$b"_plane.profile "$b"_jet2.profile | awk -F'\t' "$AWKLIB"'
        { printf "| %s | %s | %d | %s | %s | %s | %s |\n", f($2, 3), f($3, 3), $4, f($5, 3), f($6, 3), f($12, 3), f($18, 3) }'
}

# losses: every comparison where a peer does better than vb, from results.tsv.
losses() {
    awk -F'\t' "$AWKLIB"'
    function label(g, m, s) { return (g == "t1" ? "Table 1 set " s : (g == "D" ? "set D" : "sharp features, set D")) ", " m }
    $1 == "group" || $1 == "bunny" { next }
    { k = $1 SUBSEP $2 SUBSEP $3; if (!(k in seen)) { seen[k] = 1; order[++n] = k; G[k] = $1; Mo[k] = $2; S[k] = $3 }
      mean[k, $4] = $8; bias[k, $4] = $15; pe[k, $4] = $16; sp[k, $4] = $17; mr[k, $4] = $18 }
    END {
        for (i = 1; i <= n; i++) {
            k = order[i]; key = label(G[k], Mo[k], S[k])
            for (j = 1; j <= 2; j++) {
                p = (j == 1 ? "plane" : "jet2")
                if (S[k] == "0") {
                    total++
                    if (mean[k, p] < mean[k, "vb"]) { lost++; printf "- %s (no noise added, lower is better): **%s** mean %.3f d, vb %.3f d\n", key, p, mean[k, p], mean[k, "vb"] }
                    continue
                }
                total++
                if (isnum(bias[k, p]) && abs(bias[k, p]) < abs(bias[k, "vb"])) { lost++
                    printf "- %s: **%s** bias %s, vb %s\n", key, p, pct(bias[k, p]), pct(bias[k, "vb"]) }
                if (G[k] != "t1") {
                    total++
                    if (pe[k, p] > pe[k, "vb"]) { lost++; printf "- %s: **%s** Pearson %.3f, vb %.3f\n", key, p, pe[k, p], pe[k, "vb"] }
                    total++
                    if (sp[k, p] > sp[k, "vb"]) { lost++; printf "- %s: **%s** Spearman %.3f, vb %.3f\n", key, p, sp[k, p], sp[k, "vb"] }
                    total++
                    if (mr[k, p] < mr[k, "vb"]) { lost++; printf "- %s: **%s** median rel. error %.3f, vb %.3f\n", key, p, mr[k, p], mr[k, "vb"] }
                }
            }
        }
        printf "\nvb loses %d of these %d head-to-head comparisons (each peer against vb on each row and metric above).\n", lost, total
    }' "$RES"
}

# bunny table
btable() {
    awk -F'\t' "$AWKLIB"'
    BEGIN {
        print "| | points | d (input units) | fits | m = 4 (of ok fits) | per fit mean (var) | per point mean (var) | time (s) |"
        print "|---|---:|---:|---:|---:|---:|---:|---:|"
        print "| paper, Table 2 | 362,291 | | | | | 0.4998 (0.0759) ¹ | 299 (Core 2, 2.40 GHz) |"
        print "| independent reference (method.md §5; whole prism) | 362,272 | of the merged set | 34,366 | 77% | | 0.4965 (0.089) | |"
    }
    $1 == "bunny" {
        printf "| %s | %d | %.4g | %s | %s | %s | %s | %.1f |\n", ($4 == "vb" ? "**vbnoise (vb)**" : $4), $5, $7,
            ($12 > 0 ? $12 " (" $23 " ok)" : "–"), (isnum($13) ? sprintf("%.1f%%", 100 * $13) : "–"),
            (isnum($10) ? sprintf("%.4f (%.4f)", $10, $11) : "–"), sprintf("%.4f (%.4f)", $8, $9), $20
    }' "$RES"
}

col() { awk -F'\t' -v g="$1" -v mo="$2" -v s="$3" -v me="$4" -v c="$5" '$1 == g && $2 == mo && $3 == s && $4 == me { print $c; exit }' "$RES"; }

# summary: the headline numbers, read from results.tsv.
summary() {
    awk -F'\t' "$AWKLIB"'
    $1 == "group" { next }
    { k = $1 SUBSEP $2 SUBSEP $3 SUBSEP $4; pm[k] = $8; pv[k] = $9; fm[k] = $10; fv[k] = $11; fits[k] = $12 " (" $23 " ok)"
      m4[k] = $13; bias[k] = $15; pe[k] = $16; if (!($2 in seenm) && $1 == "D") { seenm[$2] = 1; dm[++nd] = $2 } }
    function b3(g, mo, s,   m) { return sprintf("vb %s, plane %s, jet2 %s", pct(bias[g, mo, s, "vb"]), pct(bias[g, mo, s, "plane"]), pct(bias[g, mo, s, "jet2"])) }
    END {
        k = "bunny" SUBSEP "bunny" SUBSEP "real" SUBSEP "vb"
        if (k in pm)
            printf "- **Bunny** (real scans): vb %.4f d per fit (variance %.4f) and %.4f d per point (%.4f), %s fits, %.1f%% of the ok ones m = 4. Paper: 0.4998 d (0.0759); reference: 0.4965 d per point (0.089), 34,366 fits, 77%% m = 4.\n", fm[k], fv[k], pm[k], pv[k], fits[k], 100 * m4[k]
        for (i = 1; i <= 2; i++) {
            mo = (i == 1 ? "sphere" : "fandisk")
            if (!(("t1" SUBSEP mo SUBSEP "A" SUBSEP "vb") in pm)) continue
            printf "- **%s, bias against the realised noise**: set A %s; set B %s; set C %s.\n", mo, b3("t1", mo, "A"), b3("t1", mo, "B"), b3("t1", mo, "C")
        }
        printf "- **Set D, Pearson correlation with the truth**:"
        for (i = 1; i <= nd; i++) { mo = dm[i]
            printf " %s vb %s / plane %s / jet2 %s%s", mo, f(pe["D", mo, "D", "vb"], 3), f(pe["D", mo, "D", "plane"], 3), f(pe["D", mo, "D", "jet2"], 3), (i < nd ? ";" : ".\n") }
    }' "$RES"
}

run_s=$((end_s - start_s))
tmp=$OUT/validation.md.tmp
{
cat <<EOF
# Validation

*Generated by \`bash scripts/validate.sh\` — do not edit by hand; rerun the script.*
Run on $(date -u '+%Y-%m-%d %H:%M UTC') on $(uname -m), $(nproc) cores, CPU "$cpu".
${vbver:-vbnoise} (\`build/vbnoise\` built $(date -u -r "$VB" '+%Y-%m-%d %H:%M UTC')); sources at commit
$rev. The whole run (generating, estimating, comparing, rendering) took ${run_s} s, every
estimate on all cores (\`--threads 0\`). Seed $SEED everywhere; k = $K. Intermediate files:
\`${OUT#$ROOT/}\`.

What is checked, against the paper (\`../shared/docs/method.md\` §5) and against the two simple
peers that users have today, computed in the same run over the same k = $K neighbourhoods:
\`--method plane\` (residual deviation to a least-squares plane, like CloudCompare's Roughness)
and \`--method jet2\` (to a degree-2 height field, like CGAL's jet fitting).

## Summary

EOF
summary
losses > "$OUT/losses.md"
sed -n 's/^vb loses \([0-9]*\) of these \([0-9]*\) .*/- **Where vbnoise loses** (section 6): a peer beats vb in \1 of \2 head-to-head comparisons./p' "$OUT/losses.md"
cat <<EOF

## How to read the numbers

- **Units.** \`generate\`/\`perturb\` add noise in units of the *clean* points' d (mean
  nearest-neighbour distance), as the paper does; \`estimate\` and \`compare\` print sigma/d with
  d measured on the *noisy* points, which noise spreads apart (at 2 d noise the noisy d is far
  larger). So that rows compare with the paper's Table 1, every mean, variance, RMS and RMSE
  below is in units of the **clean d** (the script converts: sigma/clean d = sigma/noisy d ×
  noisy d / clean d, variances by the square). The column *d noisy / d clean* gives the factor
  back to what the CLI prints.
- **Mean (var)** is the mean and the variance of sigma/d. *vb per point* and the peers are per
  point (the merged sigma of Eq. 29); *vb per fit* is over the local fits' sigma_surf, which is
  what the paper's Table 1 reports.
- **Realised RMS** is the RMS of the displacements actually applied (after cancelling the
  largest 1%), and **bias** = mean per-point estimate / realised RMS − 1 (\`compare\`). For the
  paper's models the realised RMS is not published; their bias is taken against 0.957 × the
  nominal sigma, the effect of the 1% cancellation that method.md states.
- **Pearson, Spearman** correlate estimate and truth per point (set D only: a constant truth has
  no correlation); **median rel. error** is the median of |estimate − truth| / truth, **RMSE**
  the RMS of estimate − truth.
EOF

if [ $have_data = 0 ]; then
cat <<EOF

> **\`$DATA\` is absent**: the elephant, fandisk, cube and bunny rows and the pictures are
> skipped. Only the generated sphere and torus are validated below.
EOF
fi

cat <<EOF

## 1. Table 1: sets 0, A, B, C (noise 0, 0.5, 1.0, 2.0 d along the normal)

Models: a unit sphere and a torus (radii 1 and 0.4) of $SPHERE_POINTS points each
(\`vbnoise generate sphere|torus --points $SPHERE_POINTS --sigma S\`).
EOF
if [ $have_data = 1 ]; then
    el_pts=$(col t1 elephant 0 vb 5)
    el_frac=$(awk -v n="$el_pts" -v k="$K" 'BEGIN { printf "%.1f", 100 * (k + 1) / n }')
cat <<EOF
The vertices of \`elephant.off\` (\`vbnoise perturb elephant.off --sigma S\`): it has only
$el_pts vertices, so each k = $K neighbourhood spans $el_frac% of the model, thin ears and tusks
included; k is left at its default all the same, and its set 0 row shows how much of the
estimate is then shape rather than noise. Fandisk sampled at $FANDISK_SAMPLES points by area
(\`vbnoise perturb fandisk.off --sample $FANDISK_SAMPLES --sigma S\`): a CAD part with sharp
edges, which none of the paper's Table 1 models has.
EOF
fi
cat <<EOF
The paper's models (Bulldog, Bimba) are not available; its rows are shown for scale. Note that
the paper's numbers are per fit (sigma_surf), ours per point and per fit.

EOF
for s in 0 A B C; do
    echo "### Set $s (added noise $(set_sigma $s) d)"
    echo
    t1table "$s"
    echo
done

cat <<EOF
## 2. Set D: noise rising linearly from 0.25 d to 2.5 d along x

\`--ramp $RAMP --axis x\` on the same models. The paper shows set D only as a picture (Fig. 3), so
there is no number of its own to stand beside these.

EOF
dtable D
echo
for m in sphere torus elephant fandisk; do
    [ -f "$OUT/${m}_D_vb.profile" ] || continue
    echo "### Profile: $m (10 equal bins of the truth, clean d)"
    echo
    ptable "${m}_D"
    echo
done

cat <<EOF
## 3. Sharp features: set D on fandisk and on the cube

The paper states that sharp features raise the estimate slightly. Fandisk (the rows of
section 2 again) and \`cube.pwn\` (a point set with normals; \`vbnoise perturb cube.pwn --ramp
$RAMP --axis x\`), estimated with PCA normals and, in a second run (\`perturb --normals\`,
\`estimate --normals given\`), with the cube's exact normals.

EOF
if [ $have_data = 1 ]; then
    { dtable D | sed -n '1,2p'; dtable D | grep '^| fandisk '; dtable sharp | sed '1,2d'; }
    same=1
    for m in plane jet2; do
        [ "$(col sharp cube D $m 8)/$(col sharp cube D $m 9)" = "$(col sharp 'cube, given normals' D $m 8)/$(col sharp 'cube, given normals' D $m 9)" ] || same=0
    done
    if [ $same = 1 ]; then
        echo
        echo "The peers' rows with given normals equal their PCA rows: they fit in the PCA frame of their"
        echo "neighbours whatever the normals."
    fi
    echo
    echo "### Profile: cube, PCA normals (clean d)"
    echo
    ptable cube_D
    echo
    echo "### Profile: cube, given normals (clean d)"
    echo
    ptable cube_Dn
    echo
else
    echo "Skipped: \`$DATA\` is absent."
    echo
fi

cat <<EOF
## 4. The real bunny

\`vbnoise estimate ../shared/data/stanford-bunny-scans/bun.conf\`: the ten scans merged by their
rigid motions, PCA normals, and the two peers. d is the mean nearest-neighbour distance of the
merged set (about half the in-scan spacing, since overlapping scans interleave), as for the
reference. The reference fitted the whole prism; vbnoise fits only the centre's sheet. Times are
this machine's, all cores.

EOF
if [ $have_data = 1 ]; then
    btable
    echo
    echo "¹ The paper does not say whether Table 2 is per fit or per point (its Table 1 is per fit); its"
    echo "point count differs slightly from the merge of bun.conf."
    echo
else
    echo "Skipped: \`$DATA\` is absent."
    echo
fi

cat <<EOF
## 5. Pictures

EOF
if [ $have_data = 1 ]; then
cat <<EOF
Like the paper's Figs. 2 and 3 (\`vbnoise render\`, ${PNG_W} × ${PNG_H}). The bunny is seen along z
(its profile, face to the left; y up); sigma's colour range is 0 to 1.25 d, lattice size 4 to 8,
the histogram 0 to 2 d. Fandisk set D is seen along y, so the ramp runs left to right; truth and
estimate share the range 0 to 3 clean d. Grey is NaN (no estimate).

| bunny, sigma | bunny, lattice size | bunny, histogram of sigma |
|---|---|---|
| ![bunny sigma](bunny_sigma.png) | ![bunny lattice](bunny_lattice.png) | ![bunny sigma histogram](bunny_sigma_hist.png) |

| fandisk set D, true sigma | fandisk set D, vb sigma | fandisk set D, lattice size | fandisk set D, histogram of vb sigma (0 to 4 clean d) |
|---|---|---|---|
| ![fandisk truth](fandisk_D_truth.png) | ![fandisk sigma](fandisk_D_sigma.png) | ![fandisk lattice](fandisk_D_lattice.png) | ![fandisk histogram](fandisk_D_sigma_hist.png) |

EOF
else
    echo "Skipped: \`$DATA\` is absent (the pictures are of the bunny and fandisk)."
    echo
fi

cat <<EOF
## 6. Where vbnoise loses

Every row above where a peer does better than vb, found by the script: a smaller |bias| (sets
A–C, D, sharp features), a higher Pearson or Spearman correlation or a smaller median relative
error (set D, sharp features), or, with no noise added (set 0), a smaller mean estimate.
Differences are listed however small they are.

EOF
cat "$OUT/losses.md"
} > "$tmp"
mv "$tmp" "$DOC"
log "wrote $DOC in ${run_s} s of runs"
