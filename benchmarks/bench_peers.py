"""Benchmark script: see :mod:`springskin.bench.peers` (``springskin bench --peers``)."""

from springskin.bench.peers import main

if __name__ == "__main__":
    main()
