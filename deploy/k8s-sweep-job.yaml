# A hydrohil sweep as a Kubernetes Indexed Job (docs/scaling.md): 64 pods, pod I runs
# shard I/64 (JOB_COMPLETION_INDEX) into a shared volume; the merge Job runs after it.
#   kubectl apply -f deploy/k8s-sweep-job.yaml
#   kubectl wait --for=condition=complete job/hydrohil-sweep --timeout=2h
#   kubectl apply -f deploy/k8s-sweep-merge.yaml
# The image holds the hydrohil binary and the repository's sweeps/, scenarios/, plants/
# under /hydrohil; the PersistentVolumeClaim "sweep-out" (ReadWriteMany) holds the shards.
apiVersion: batch/v1
kind: Job
metadata:
  name: hydrohil-sweep
spec:
  completionMode: Indexed
  completions: 64
  parallelism: 64
  backoffLimitPerIndex: 2      # a failed shard is retried alone (Kubernetes ≥ 1.29)
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: shard
          image: registry.example.invalid/hydrohil:0.1.0
          workingDir: /hydrohil
          command: ["sh", "-c"]
          args:
            - >-
              exec hydrohil sweep sweeps/fig9-mc.toml
              --out /out/fig9-mc/shard-$JOB_COMPLETION_INDEX
              --shard $JOB_COMPLETION_INDEX/64 --jobs 2 --no-plot
          resources:
            requests: { cpu: "2", memory: 1Gi }
            limits: { cpu: "2", memory: 2Gi }
          volumeMounts:
            - { name: out, mountPath: /out }
      volumes:
        - name: out
          persistentVolumeClaim: { claimName: sweep-out }
