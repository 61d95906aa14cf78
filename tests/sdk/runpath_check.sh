#!/usr/bin/env bash
# Fails naming every ELF file under the given folders whose RUNPATH or RPATH has an element
# the dynamic loader would resolve against the current folder: an empty one (a leading,
# trailing or doubled ':') or a relative one. Run on the build tree and on installs, so a
# library planted among the files a user converts is never loaded into mtk.
#   runpath_check.sh DIR...
set -euo pipefail
bad=0 checked=0
while IFS= read -r -d '' file; do
  head -c 4 "$file" 2>/dev/null | grep -q $'^\x7fELF' || continue
  checked=$((checked + 1))
  while IFS= read -r path; do
    IFS=':' read -r -a elements <<<"$path"
    [[ "$path" == *: || "$path" == :* || "$path" == *::* || -z "$path" ]] && { echo "$file: empty element in '$path'"; bad=1; continue; }
    for e in "${elements[@]}"; do
      case "$e" in
        /* | '$ORIGIN' | '$ORIGIN/'* | '${ORIGIN}' | '${ORIGIN}/'*) ;;
        *) echo "$file: relative element '$e' in '$path'"; bad=1 ;;
      esac
    done
  done < <(readelf -d "$file" 2>/dev/null | sed -n 's/.*(R\(UN\)\{0,1\}PATH).*\[\(.*\)\]$/\2/p')
done < <(find "$@" -type f -not -path '*/CMakeFiles/*' -print0)
[ "$checked" -gt 0 ] || { echo "no ELF files under $*"; exit 1; }
[ "$bad" -eq 0 ] && echo "runpath ok: $checked ELF files"
exit "$bad"
