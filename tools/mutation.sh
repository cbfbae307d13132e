#!/usr/bin/env bash
# Mutation testing of the pure-Python modules that turn numbers into decisions (issue 15):
# montecarlo/metrics, planner/slices, onboard/engine, and the readers' despiking, IGRA2 reader and
# QC report ("readers": weather/despike, weather/igra2, quality) (override with MODULES=...),
# with mutmut 3.
#
#   pip install -e ".[mutation]"   (mutmut 3.8.1)
#   bash tools/mutation.sh                       # all three, one worker
#   MODULES=metrics bash tools/mutation.sh       # one of them
#   JOBS=2 WORKDIR=/tmp/mut bash tools/mutation.sh
#   MODULES=engine bash tools/mutation.sh 'airdrop.onboard.engine.xǁEngineǁ_prepare*'
#                                                # only the mutants whose names match
#
# It copies src/, tests/ and pyproject.toml into WORKDIR (a temporary folder by default), so the
# work tree is never touched, and runs for each mutant only the tests that reach the mutated
# function (mutmut's per-function test map) out of the test files listed below.  The numba
# kernels are not mutated (they are checked against scipy and closed forms elsewhere).  Long:
# about 15 minutes for metrics (361 mutants) on a loaded 2-core machine; slices (1,013) and
# engine (2,102 mutants, test_onboard.py alone takes 3.5 minutes) take hours: give them
# mutant-name patterns.  Prints mutmut's
# summary and the surviving mutants; `cd WORKDIR && mutmut show NAME` shows one.
set -euo pipefail
repo=${REPO:-$(cd "$(dirname "$0")/.." && pwd)}
work=${WORKDIR:-$(mktemp -d -t airdrop-mutation-XXXXXX)}
jobs=${JOBS:-1}
modules=${MODULES:-"metrics slices engine"}

only=()
tests=()
for m in $modules; do
    case $m in
        metrics) only+=("src/airdrop/montecarlo/metrics.py")
                 tests+=("tests/unit/test_metrics.py" "tests/unit/test_mutation_probes.py") ;;
        slices)  only+=("src/airdrop/planner/slices.py")
                 tests+=("tests/unit/test_planner.py" "tests/unit/test_mutation_probes.py"
                         "tests/unit/test_input_files.py") ;;
        engine)  only+=("src/airdrop/onboard/engine.py")
                 tests+=("tests/unit/test_onboard.py" "tests/unit/test_mutation_probes.py") ;;
        readers) only+=("src/airdrop/weather/despike.py" "src/airdrop/weather/igra2.py"
                         "src/airdrop/quality.py")
                 tests+=("tests/integration/test_wind_qc.py"
                         "tests/integration/test_weather_text_soundings.py") ;;
        *) echo "unknown module $m (metrics, slices, engine, readers)" >&2; exit 2 ;;
    esac
done

mkdir -p "$work"
rm -rf "$work/src" "$work/tests" "$work/mutants"
cp -a "$repo/src" "$repo/tests" "$repo/pyproject.toml" "$work/"
# mutmut runs the tests from WORKDIR/mutants, whose ../shared must be the real data folder
if [ -d "$repo/../shared" ] && [ ! -e "$work/shared" ]; then
    ln -s "$(cd "$repo/../shared" && pwd)" "$work/shared"
fi
cd "$work"
{
    echo "[mutmut]"
    echo "source_paths = src"
    echo "only_mutate ="
    printf '    %s\n' "${only[@]}"
    echo "pytest_add_cli_args_test_selection ="
    printf '    %s\n' $(printf '%s\n' "${tests[@]}" | sort -u)
    echo "pytest_add_cli_args ="
    echo "    -p"
    echo "    no:cacheprovider"
    # these two inspect the onboard package's own imports, which mutmut's trampolines change
    echo "    --deselect=tests/unit/test_onboard.py::test_onboard_imports_only_numpy_and_the_standard_library"
    echo "    --deselect=tests/unit/test_onboard.py::test_onboard_runs_without_scipy_xarray_numba_or_airdrop"
} > setup.cfg
unset PYTHONPATH   # mutmut puts mutants/src first on sys.path itself
echo "mutating ${only[*]} in $work with $jobs worker(s)"
nice -n 10 mutmut run --max-children "$jobs" "$@" || true
mutmut export-cicd-stats >/dev/null 2>&1 || true
if [ -f mutants/mutmut-cicd-stats.json ]; then cat mutants/mutmut-cicd-stats.json; echo; fi
echo "surviving mutants:"
mutmut results
