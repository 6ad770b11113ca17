# Benchmark v2's extra pulls (scripts/release2.sh data), toward Where2Act's offline scale of 10,000
# positives per primitive: configs/collect_v2_pushpull_z.yaml's 5000 clouds give about 2,100 pull
# positives (0.45 a cloud). Pulls only, 64 trials a cloud, at friction 4. Measured on 24 clouds: 1.9
# pull positives a cloud (3.0 % of trials; 57 % start in collision), 4.3 s a cloud with one worker
# beside other work; 4200 clouds give about 8,000 more, about 3 h on 2 cores (it resumes).
split: train
settings: [z]
primitives: [pulling]
interactions: 64
observations: 4200
seed: 22
physics: {friction: 4.0}
