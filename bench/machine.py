"""The machine a benchmark ran on, as every record under bench/results/ holds it (python3,
standard library): host name, CPU model (/proc/cpuinfo), cores and the load averages over 1, 5
and 15 minutes. Used by scripts/bench_record.sh and bench/ab_sim.py; crowdctl-game's
--bench-json writes the same fields (game/headless.cpp, machine_json)."""
import os
import platform


def cpu_model():
    """The first "model name" of /proc/cpuinfo, else the platform's processor string."""
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def machine():
    return {"host": platform.node(), "cpu": cpu_model(), "cores": os.cpu_count(),
            "load_average": list(os.getloadavg())}
