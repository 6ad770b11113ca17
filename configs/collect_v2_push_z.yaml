# Benchmark v2's extra pushes (scripts/release2.sh data), toward Where2Act's offline scale of 10,000
# positives per primitive: configs/collect_v2_pushpull_z.yaml's 5000 clouds give about 3,800 push
# positives. Pushes only, 64 trials a cloud, at friction 4. Measured on 24 clouds: 4.4 push
# positives a cloud (6.9 % of trials; 75 % invalid), 4.2 s a cloud with one worker beside other
# work; 1400 clouds give about 6,200 more, about 1 h on 2 cores (it resumes).
split: train
settings: [z]
primitives: [pushing]
interactions: 64
observations: 1400
seed: 23
physics: {friction: 4.0}
