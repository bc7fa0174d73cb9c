"""sph_ros.bench: the work-precision, throughput and stress benchmarks (`sph_bench`).

    sph_bench precision  [--quick] [--out DIR]   error against run time: wall pressure vs
                                                 Buchner, sloshing period, floor pressure at
                                                 rest; the dam break front and the Buchner
                                                 validation (validation.py) as tables
    sph_bench throughput [--quick] [--out DIR]   ms/step vs N, optional terms, JIT, node overhead
    sph_bench stress     [--quick] [--out DIR]   stability cases; exit status 1 if any fails
    sph_bench peers      [--quick] [--out DIR]   DFSPH dam break against SPlisHSPlasH
    sph_bench container  [--quick] [--out DIR]   a liquid in a moving container vs analytic
                                                 answers; exit status 1 if one is off
    sph_bench bodies     [--quick] [--out DIR]   rigid bodies vs Archimedes and the liquid's
                                                 momentum balance; exit status 1 if one is off

Every command writes NAME.md and NAME.json (and precision.png, validation_dam_break.png) into --out and prints the
markdown. All runs go through measure.run, so every number is measured the same way.
"""
