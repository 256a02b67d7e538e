"""Benchmark script: see :mod:`springskin.bench.controller` (also run by ``springskin bench``)."""

from springskin.bench.controller import main

if __name__ == "__main__":
    main()
