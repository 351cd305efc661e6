vmpc: 1
name: bench-push-seen
description: 'Table 1, seen objects: 20 single-object pushes; random actions vs DNA/SNA
  with the two costs'
bench:
  suite: push-seen
  methods:
    random:
      recipe: recipes/random.yaml
      overrides: []
    dna-neglogprob:
      recipe: recipes/dna_neglogprob.yaml
      overrides: []
    dna-expdist:
      recipe: recipes/dna_expdist.yaml
      overrides: []
    sna-expdist:
      recipe: recipes/sna_expdist.yaml
      overrides: []
  episodes: null
  workers: 2
  executor: multiprocessing
  overrides: []
  out: /work/main/runs/bench/push-seen
  media: false
