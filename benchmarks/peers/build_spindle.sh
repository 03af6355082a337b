#!/usr/bin/env bash
# Build SPINdle 2.2.x from its public source and the benchmark harness SpindleRun beside it.
#
#   benchmarks/peers/build_spindle.sh SRC OUT
#
# SRC: a checkout of github.com/NICTA/SPINdle (its build.xml is Ant; this does the same with
# plain javac).  OUT receives spindle.jar, SpindleRun.class and classpath.txt (the classpath
# bench_scale.py --spindle OUT uses).  JAXB is no longer part of the JDK (11+): the Debian
# packages libjaxb-api-java and libjaxb-java provide it under /usr/share/java.
set -euo pipefail
SRC=$(cd "$1" && pwd)
OUT=$(mkdir -p "$2" && cd "$2" && pwd)
HERE=$(cd "$(dirname "$0")" && pwd)
J=${JAXB_DIR:-/usr/share/java}
DEPS=""
for jar in jaxb-api jaxb-runtime jaxb-core javax.activation istack-commons-runtime txw2 stax-ex FastInfoset; do
    [ -f "$J/$jar.jar" ] || { echo "missing $J/$jar.jar (apt-get install libjaxb-api-java libjaxb-java)" >&2; exit 1; }
    DEPS="$DEPS:$J/$jar.jar"
done
DEPS=${DEPS#:}
CLASSES="$OUT/classes"
rm -rf "$CLASSES" && mkdir -p "$CLASSES/spindle/resources"
find "$SRC/src" -name '*.java' ! -path '*/spindle/test/*' > "$OUT/sources.txt"
javac -nowarn -encoding UTF-8 -d "$CLASSES" -cp "$DEPS" @"$OUT/sources.txt"
cp "$SRC"/src/*.xsd "$CLASSES/"
cp "$SRC"/src/spindle/resources/* "$CLASSES/spindle/resources/"
cp "$SRC"/LICENSE "$SRC"/README "$SRC"/RELEASE_NOTES "$CLASSES/"
printf 'Main-Class: spindle.ReasonerMain\n' > "$OUT/manifest.txt"
jar cfm "$OUT/spindle.jar" "$OUT/manifest.txt" -C "$CLASSES" .
rm -rf "$CLASSES"
javac -nowarn -d "$OUT" -cp "$OUT/spindle.jar:$DEPS" "$HERE/SpindleRun.java"
echo "$OUT/spindle.jar:$DEPS:$OUT" > "$OUT/classpath.txt"
echo "built $OUT/spindle.jar ($(unzip -p "$OUT/spindle.jar" README | grep -m1 -o 'version [0-9.]*'))"
