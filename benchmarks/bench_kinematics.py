"""Benchmark script: see :mod:`springskin.bench.kinematics` (also run by ``springskin bench``)."""

from springskin.bench.kinematics import main

if __name__ == "__main__":
    main()
