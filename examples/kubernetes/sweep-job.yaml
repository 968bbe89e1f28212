# A sweep as a Kubernetes Indexed Job: pod K of N runs `--shard K/N` into the shared volume;
# merge afterwards with `hil-runner sweep merge /data/out/shard-* --out /data/out/merged`.
# The image holds the repository with dist/*.fmu packed and hil-runner built in release.
apiVersion: batch/v1
kind: Job
metadata:
  name: ce150-sweep
spec:
  completionMode: Indexed
  completions: 4
  parallelism: 4
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: sweep
          image: ce150-fmi:latest
          workingDir: /ce150-fmi
          command: ["/bin/sh", "-c"]
          args:
            - >-
              target/release/hil-runner sweep examples/sweep-table2.toml
              --shard "${JOB_COMPLETION_INDEX}/4" --jobs 2
              --out "/data/out/shard-${JOB_COMPLETION_INDEX}"
          resources:
            requests: { cpu: "2" }
          volumeMounts:
            - { name: data, mountPath: /data }
      volumes:
        - name: data
          persistentVolumeClaim: { claimName: ce150-sweep-data }
