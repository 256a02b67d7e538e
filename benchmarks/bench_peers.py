"""Benchmark script: see :mod:`springskin.peers.bench` (``springskin bench --peers``)."""

from springskin.peers.bench import main

if __name__ == "__main__":
    main()
