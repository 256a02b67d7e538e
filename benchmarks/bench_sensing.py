"""Benchmark script: see :mod:`springskin.bench.sensing` (also run by ``springskin bench``)."""

from springskin.bench.sensing import main

if __name__ == "__main__":
    main()
