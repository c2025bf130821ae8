#!/usr/bin/env bash
# Build the jaxbc wall library for OpenFOAM v1912 as packaged by Debian/Ubuntu (libopenfoam,
# openfoam), which ships libraries but no headers and no wmake: the headers come from the
# source package of the same version, fetched here when missing. One library per solver.
#
# usage: ./build.sh [--add-deb-src] [SOLVER...]
#   SOLVER: twoPhaseEulerFoam, reactingTwoPhaseEulerFoam (default: both)
# writes lib/libjaxbcWall-<solver>.so next to this script; load it in system/controlDict with
#   libs ("<this directory>/lib/libjaxbcWall-<solver>.so");
#
# The headers need a deb-src entry for this machine's suite (apt-get source). Without one,
# build.sh changes nothing: it prints the command that adds one and stops. --add-deb-src (as
# root) adds it: a deb-src twin of each of the machine's deb entries (the same mirrors, suites
# and keys) in /etc/apt/sources.list.d/jaxbc-openfoam-src.{sources,list}, then apt-get update.
#
# environment:
#   FOAM_SRC_TREE     an OpenFOAM v1912 source tree (default: the Debian source package,
#                     downloaded and unpacked under JAXBC_FOAM_CACHE)
#   JAXBC_FOAM_CACHE  where to keep it (default: ${XDG_CACHE_HOME:-~/.cache}/jaxbc/openfoam-v1912)
#   FOAM_LIB_DIR      the OpenFOAM libraries (default: /usr/lib)
#   CXX, CC           compilers (default: g++, gcc)
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
CXX=${CXX:-g++}
CC=${CC:-gcc}
libdir=${FOAM_LIB_DIR:-/usr/lib}
cache=${JAXBC_FOAM_CACHE:-${XDG_CACHE_HOME:-$HOME/.cache}/jaxbc/openfoam-v1912}
add_deb_src=no
solvers=()
for a in "$@"; do
    case $a in
        --add-deb-src) add_deb_src=yes ;;
        -h | --help) sed -n '2,/^set -euo/{/^set -euo/d;s/^# \{0,1\}//;p}' "$0"; exit 0 ;;
        *) solvers+=("$a") ;;
    esac
done
if [ ${#solvers[@]} -eq 0 ]; then
    solvers=(twoPhaseEulerFoam reactingTwoPhaseEulerFoam)
fi
for s in "${solvers[@]}"; do
    case $s in
        twoPhaseEulerFoam | reactingTwoPhaseEulerFoam) ;;
        *) echo "build.sh: unknown solver $s (twoPhaseEulerFoam, reactingTwoPhaseEulerFoam)" >&2
           exit 2 ;;
    esac
done

say() { echo "build.sh: $*" >&2; }

# --- the headers: a v1912 source tree --------------------------------------------------
tree=${FOAM_SRC_TREE:-}
if [ -z "$tree" ]; then
    tree=$(ls -d "$cache"/openfoam-OpenFOAM-v1912* 2>/dev/null | head -n 1 || true)
fi
if [ -z "$tree" ] || [ ! -f "$tree/src/OpenFOAM/db/IOobject/IOobject.H" ]; then
    if [ -n "${FOAM_SRC_TREE:-}" ]; then
        say "FOAM_SRC_TREE=$FOAM_SRC_TREE has no src/OpenFOAM"
        exit 1
    fi
    mkdir -p "$cache"
    cd "$cache"
    if ! ls openfoam_*.orig.tar.* >/dev/null 2>&1; then
        say "fetching the OpenFOAM source package (headers) into $cache"
        if ! err=$(apt-get source --download-only openfoam 2>&1 >/dev/null); then
            if [ "$add_deb_src" = no ]; then
                say "apt-get source openfoam failed: ${err##*$'\n'}"
                say "the headers come from the openfoam source package, which needs a deb-src"
                say "entry for this machine's suite; this command adds one (a deb-src twin of"
                say "each deb entry, in /etc/apt/sources.list.d/jaxbc-openfoam-src.*) and builds:"
                sudo=; [ "$(id -u)" = 0 ] || sudo="sudo "
                say ""
                say "    $sudo$here/build.sh --add-deb-src ${solvers[*]}"
                say ""
                say "or set FOAM_SRC_TREE to an OpenFOAM v1912 source tree. Nothing was changed."
                exit 1
            fi
            if [ "$(id -u)" != 0 ]; then
                say "--add-deb-src changes the package sources: run it as root"
                exit 1
            fi
            # deb-src twins of this machine's own deb entries (same mirrors, suites, keys)
            src=/etc/apt/sources.list.d/jaxbc-openfoam-src
            say "adding deb-src entries: $src.sources, $src.list"
            for f in /etc/apt/sources.list.d/*.sources; do
                [ -e "$f" ] && grep -q '^Types:.*deb' "$f" || continue
                sed 's/^Types:.*/Types: deb-src/' "$f"
                echo
            done > "$src.sources"
            grep -hs '^deb ' /etc/apt/sources.list /etc/apt/sources.list.d/*.list \
                | sed 's/^deb /deb-src /' > "$src.list" || true
            apt-get update -qq
            apt-get source --download-only openfoam >/dev/null
        fi
    fi
    say "unpacking the headers"
    tar xf openfoam_*.orig.tar.* --wildcards '*/src' \
        '*/applications/solvers/multiphase/twoPhaseEulerFoam'
    tree=$(ls -d "$cache"/openfoam-OpenFOAM-v1912* | head -n 1)
    cd "$here"
fi
S=$tree/src

# lnInclude: every source file of a library directory in one flat directory (as wmakeLnInclude)
lninclude() {
    local d=$1
    [ -d "$d/lnInclude" ] && return 0
    mkdir -p "$d/lnInclude.tmp"
    find "$d" -path "$d/lnInclude*" -prune -o -type f \( -name '*.[CHh]' -o -name '*.[ch]xx' \
        -o -name '*.[ch]pp' -o -name '*.type' \) -exec ln -s -t "$d/lnInclude.tmp" {} + \
        2>/dev/null || true
    mv "$d/lnInclude.tmp" "$d/lnInclude"
}

common_dirs=(
    "$S/OpenFOAM" "$S/OSspecific/POSIX" "$S/finiteVolume" "$S/meshTools"
    "$S/transportModels/compressible" "$S/thermophysicalModels/basic"
    "$S/TurbulenceModels/compressible" "$S/TurbulenceModels/turbulenceModels"
    "$S/TurbulenceModels/phaseCompressible"
)
R=$S/phaseSystemModels/reactingEulerFoam
T=$tree/applications/solvers/multiphase/twoPhaseEulerFoam

flags=(-std=c++11 -pthread -DOPENFOAM=1912 -DWM_DP -DWM_LABEL_SIZE=32 -DNoRepository
       -ftemplate-depth-100 -fPIC -O3 -Wall -Wextra -Wold-style-cast -Wnon-virtual-dtor
       -Wno-unused-parameter -Wno-invalid-offsetof -Wno-attributes -Wno-unknown-pragmas)

mkdir -p "$here/lib"
for solver in "${solvers[@]}"; do
    if [ "$solver" = twoPhaseEulerFoam ]; then
        solver_dirs=("$T/twoPhaseSystem" "$T/interfacialModels")
        solver_libs=(-lcompressibleTwoPhaseSystem -lcompressibleEulerianInterfacialModels
                     -lphaseCompressibleTurbulenceModels)
    else
        solver_dirs=("$R/reactingTwoPhaseEulerFoam/twoPhaseSystem" "$R/phaseSystems"
                     "$R/interfacialModels" "$R/interfacialCompositionModels"
                     "$R/derivedFvPatchFields")
        solver_libs=(-lreactingPhaseSystem -lreactingTwoPhaseSystem
                     -ltwoPhaseReactingTurbulenceModels)
    fi
    inc=(-I"$here")
    for d in "${solver_dirs[@]}" "${common_dirs[@]}"; do
        [ -d "$d" ] || { say "missing $d in the source tree"; exit 1; }
        lninclude "$d"
        inc+=(-I"$d/lnInclude")
    done
    inc+=(-I"$S/transportModels/incompressible/transportModel")
    obj=$here/build/$solver
    mkdir -p "$obj"
    say "$solver: compiling"
    # the wall model: C, its symbol kept inside this library
    "$CC" -std=c99 -O2 -fPIC -fvisibility=hidden -c "$here/jaxbc_wall.c" -o "$obj/jaxbc_wall.o"
    "$CXX" "${flags[@]}" "${inc[@]}" -o "$obj/slip.o" \
        -c "$here/jaxbcParticleSlip/jaxbcParticleSlipFvPatchVectorField.C"
    "$CXX" "${flags[@]}" "${inc[@]}" -o "$obj/theta.o" \
        -c "$here/jaxbcParticleTheta/jaxbcParticleThetaFvPatchScalarField.C"
    "$CXX" -shared -pthread -o "$here/lib/libjaxbcWall-$solver.so" "$obj/slip.o" "$obj/theta.o" \
        "$obj/jaxbc_wall.o" -L"$libdir" -Wl,-rpath,"$libdir" "${solver_libs[@]}" \
        -lfiniteVolume -lmeshTools -lOpenFOAM -lm
    say "wrote $here/lib/libjaxbcWall-$solver.so"
done
