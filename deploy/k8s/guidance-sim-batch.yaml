# A sweep of guidance-sim runs split over a Kubernetes Indexed Job: pod i runs shard i/N of the
# (scenario, seed) pairs and writes shard-i.jsonl to the shared results volume. Merge with
# deploy/merge-results (docs/batch.md). Set completions = N and keep N in the --shard argument.
apiVersion: batch/v1
kind: Job
metadata:
  name: walkguide-sweep
spec:
  completionMode: Indexed
  completions: 8          # N shards
  parallelism: 8
  backoffLimit: 2
  template:
    spec:
      restartPolicy: Never
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
      containers:
        - name: guidance-sim
          image: walkguide:latest   # built from deploy/Dockerfile
          command: ["/bin/sh", "-c"]
          args:
            - >-
              exec guidance-sim batch /opt/walkguide/sim/scenarios/*.json
              --seeds 1..300 --jobs 2
              --shard ${JOB_COMPLETION_INDEX}/8
              --out /results/shard-${JOB_COMPLETION_INDEX}.jsonl
          resources:
            requests: {cpu: "2", memory: "1Gi"}
            limits: {cpu: "2", memory: "2Gi"}
          volumeMounts:
            - {name: results, mountPath: /results}
      volumes:
        - name: results
          persistentVolumeClaim:
            claimName: walkguide-results
