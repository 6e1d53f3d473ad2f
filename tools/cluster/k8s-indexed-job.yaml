# A twin sweep as a Kubernetes Indexed Job: pod i runs shard i of `completions`; a second Job
# merges the shards once they are complete.
#
#   kubectl apply -f tools/cluster/k8s-indexed-job.yaml -l step=shards
#   kubectl wait --for=condition=complete job/twin-sweep --timeout=24h
#   kubectl apply -f tools/cluster/k8s-indexed-job.yaml -l step=merge
#
# `twin sweep --shard auto` reads JOB_COMPLETION_INDEX (set by Kubernetes in Indexed Jobs) and
# TWIN_SHARD_COUNT, which Kubernetes does not export: keep it equal to spec.completions.
# IMAGE is any image holding the repository at /src/vslam-twin with target/release/twin built
# (`cargo build --release`); the claim twin-sweep-out must be ReadWriteMany so the merge sees
# every shard. A failed pod is retried (backoffLimitPerIndex) and resumes from its runs.csv.
apiVersion: batch/v1
kind: Job
metadata:
  name: twin-sweep
  labels: { step: shards }
spec:
  completionMode: Indexed
  completions: 8
  parallelism: 8
  backoffLimitPerIndex: 2
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: twin
          image: IMAGE
          workingDir: /src/vslam-twin
          command: ["sh", "-c"]
          args:
            - >-
              target/release/twin sweep scenarios/sweeps/encoder_noise.ron --shard auto
              --jobs 4 --out /out/shard-$JOB_COMPLETION_INDEX
          env:
            - name: TWIN_SHARD_COUNT
              value: "8" # = spec.completions
          resources:
            requests: { cpu: "4", memory: 4Gi }
          volumeMounts:
            - { name: out, mountPath: /out }
      volumes:
        - name: out
          persistentVolumeClaim: { claimName: twin-sweep-out }
---
apiVersion: batch/v1
kind: Job
metadata:
  name: twin-sweep-merge
  labels: { step: merge }
spec:
  backoffLimit: 0
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: merge
          image: IMAGE
          workingDir: /src/vslam-twin
          command: ["sh", "-c"]
          args:
            - >-
              target/release/twin sweep merge --spec scenarios/sweeps/encoder_noise.ron
              /out/shard-* --out /out/merged
          volumeMounts:
            - { name: out, mountPath: /out }
      volumes:
        - name: out
          persistentVolumeClaim: { claimName: twin-sweep-out }
