# Reads a `cats sweep` sweep.csv and prints a Markdown table with one row per grid point and
# controller: the swept values, the worst over the seeds of max |e| after 0.3 s, RMS u and the
# fraction of time saturated (metrics saturated_fraction: |u| at the command limit), and a mark on
# rows that saturate more than `sat_mark` of the time (default 0.01), and the spec verdict (columns
# spec_pass, spec_violations; docs/spec.md): "pass" when every seed passes, else "fail" with the
# number of failing seeds and the union of the keys they violate. A grid point where any seed
# failed shows "diverged" with the number of failed seeds.
# Usage: awk -f scripts/plc-table.awk [-v sat_mark=0.01] DIR/sweep.csv
# (mawk-compatible: the quoted CSV fields are split by hand.)
function split_csv(line, out,    n, i, c, field, quoted) {
  n = 0; field = ""; quoted = 0
  for (i = 1; i <= length(line); i++) {
    c = substr(line, i, 1)
    if (quoted) {
      if (c == "\"") {
        if (substr(line, i + 1, 1) == "\"") { field = field "\""; i++ } else quoted = 0
      } else field = field c
    } else if (c == "\"") quoted = 1
    else if (c == ",") { out[++n] = field; field = "" }
    else field = field c
  }
  out[++n] = field
  return n
}
function worse(a, b) { return a == "" ? b : (b + 0 > a + 0 ? b : a) }
BEGIN { if (sat_mark == "") sat_mark = 0.01 }
NR == 1 {
  ncol = split_csv($0, head)
  for (i = 1; i <= ncol; i++) col[head[i]] = i
  nkeys = col["seed"] - 1
  line = "|"; rule = "|"
  for (i = 1; i <= nkeys; i++) { line = line " " head[i] " |"; rule = rule "---|" }
  print line " controller | max \\|e\\| after 0.3 s (m) | RMS u (V) | time at ±limit | | spec |"
  print rule "---|---:|---:|---:|---|---|"
  next
}
{
  split_csv($0, f)
  key = ""
  for (i = 1; i <= nkeys; i++) key = key "| " f[i] " "
  key = key "| " f[col["controller"]] " "
  if (!(key in seen)) { seen[key] = 1; order[++groups] = key }
  runs[key]++
  if (("spec_pass" in col) && f[col["spec_pass"]] != "true") {
    spec_failed[key]++
    nv = split(f[col["spec_violations"]], v, ";")
    for (i = 1; i <= nv; i++) if (!((key, v[i]) in violated)) { violated[key, v[i]] = 1; keys[key] = keys[key] (keys[key] == "" ? "" : ", ") v[i] }
  }
  if (f[col["complete"]] != "true") failed[key]++
  else {
    err[key] = worse(err[key], f[col["max_abs_error_after_0p3s_m"]])
    rms[key] = worse(rms[key], f[col["rms_u_v"]])
    sat[key] = worse(sat[key], f[col["saturated_fraction"]])
  }
}
END {
  for (g = 1; g <= groups; g++) {
    k = order[g]
    if (failed[k]) e = sprintf("diverged (%d of %d)", failed[k], runs[k]); else e = sprintf("%.3g", err[k])
    r = rms[k] == "" ? "–" : sprintf("%.2f", rms[k])
    s = sat[k] == "" ? "–" : sprintf("%.1f %%", 100 * sat[k])
    mark = (sat[k] != "" && sat[k] + 0 > sat_mark + 0) ? "**saturates**" : ""
    verdict = !("spec_pass" in col) ? "–" : spec_failed[k] ? sprintf("fail (%d of %d): %s", spec_failed[k], runs[k], keys[k]) : "pass"
    print k "| " e " | " r " | " s " | " mark " | " verdict " |"
  }
}
