#!/bin/sh
# tests/check_links.sh FILE.md... — checks that every relative link in the given Markdown
# files resolves: the target of each [text](target), ![alt](target) and each HTML src="" or
# href="" must exist relative to the file's folder, and a #fragment into a Markdown file
# must name one of its headings (as GitHub makes anchors: lower case, punctuation dropped,
# spaces as hyphens). Absolute URLs (scheme:...) are not checked. Links inside fenced code
# blocks and `code spans` are not links. Prints each broken link as FILE:LINE: target and
# exits 1 if there is one; the last line counts the links checked.
set -u
[ $# -gt 0 ] || { echo "usage: check_links.sh FILE.md..." >&2; exit 2; }

# The anchors of a Markdown file's headings, one a line.
anchors() {
    awk '/^(```|~~~)/ { fence = !fence; next }
         !fence && /^#+[ \t]/ {
             h = $0; sub(/^#+[ \t]+/, "", h); sub(/[ \t]+#*[ \t]*$/, "", h)
             h = tolower(h); gsub(/[^a-z0-9 _-]/, "", h); gsub(/ /, "-", h)
             print h
         }' "$1"
}

# Every link target of a file as LINE<tab>TARGET.
links() {
    awk '/^(```|~~~)/ { fence = !fence; next }
         fence { next }
         {
             s = $0; gsub(/`[^`]*`/, "", s)
             t = s
             while (match(t, /\]\([^) \t]+/)) {
                 print NR "\t" substr(t, RSTART + 2, RLENGTH - 2); t = substr(t, RSTART + RLENGTH)
             }
             t = s
             while (match(t, /(src|href)="[^"]*"/)) {
                 u = substr(t, RSTART, RLENGTH); sub(/^[a-z]+="/, "", u); sub(/"$/, "", u)
                 print NR "\t" u; t = substr(t, RSTART + RLENGTH)
             }
         }' "$1"
}

bad=0
n=0
tab=$(printf '\t')
for f in "$@"; do
    [ -f "$f" ] || { echo "check_links: $f: no such file"; bad=$((bad + 1)); continue; }
    dir=$(dirname "$f")
    list=$(links "$f")
    [ -n "$list" ] || continue
    while IFS="$tab" read -r line target; do
        case $target in
        [a-zA-Z]*:*) continue ;; # http:, https:, mailto:
        esac
        n=$((n + 1))
        path=${target%%#*}
        frag=
        case $target in *'#'*) frag=${target#*#} ;; esac
        if [ -z "$path" ]; then
            file=$f
        else
            file=$dir/$path
        fi
        if [ ! -e "$file" ]; then
            echo "check_links: $f:$line: $target: $file does not exist"
            bad=$((bad + 1))
            continue
        fi
        if [ -n "$frag" ]; then
            case $file in
            *.md)
                if ! anchors "$file" | grep -qx -- "$frag"; then
                    echo "check_links: $f:$line: $target: no heading #$frag in $file"
                    bad=$((bad + 1))
                fi
                ;;
            esac
        fi
    done <<EOF
$list
EOF
done
if [ "$bad" -gt 0 ]; then
    echo "links: $n checked, $bad broken"
    exit 1
fi
echo "links: $n checked, all resolve"
